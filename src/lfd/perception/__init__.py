"""lfd.perception"""
