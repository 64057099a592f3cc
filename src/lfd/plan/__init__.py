"""lfd.plan"""
