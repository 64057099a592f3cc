"""lfd.robots"""
