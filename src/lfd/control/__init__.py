"""lfd.control"""
