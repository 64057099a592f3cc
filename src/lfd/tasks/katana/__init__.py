"""lfd.tasks.katana"""
