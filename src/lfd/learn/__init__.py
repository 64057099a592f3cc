"""lfd.learn"""
