"""Baufix assemblies in three dimensions: part meshes, 3-D layouts of plans, scenes on a table.

The data types live in :mod:`.model` (shared by the layout and by the photo renderer).
"""
