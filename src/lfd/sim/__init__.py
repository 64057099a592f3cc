"""lfd.sim"""
