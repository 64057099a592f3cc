"""lfd.tasks"""
