"""lfd.viz"""
