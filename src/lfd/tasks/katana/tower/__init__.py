"""lfd.tasks.katana.tower"""
