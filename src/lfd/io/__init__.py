"""lfd.io"""
