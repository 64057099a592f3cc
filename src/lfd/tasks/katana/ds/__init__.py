"""lfd.tasks.katana.ds"""
