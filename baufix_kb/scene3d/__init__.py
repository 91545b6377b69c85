"""Baufix assemblies in three dimensions: part meshes, 3-D layouts of plans, scenes on a table.

- :mod:`.model` -- the data types (``Mesh``, ``Part3D``, ``Scene3D``), shared with the renderers;
- :mod:`.meshes` -- closed meshes of the parts with mating features and inside tests;
- :mod:`.collide` -- the interpenetration test of two placed parts;
- :mod:`.layout3d` -- ``layout_plan_3d``: a plan laid out in 3-D, resting on the table;
- :mod:`.scene` -- ``build_scene`` (assemblies and loose parts on a table) and
  ``interpenetrations``.
"""
