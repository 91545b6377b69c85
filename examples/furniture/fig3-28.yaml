# A scene like Fig. 3.28(a) of the thesis: one table, three chairs at it (the one at the
# right front nearest to a virtual feature of the table), a chair standing on the table,
# a chair turned away from the table, and a rack against the wall.
scene: fig3-28
description: one table with three chairs; a chair on the table and one turned away are left out
units: m
items:
  - {id: table, type: table1, position: [0.0, 0.0], yaw: 0}
  - {id: chair-right-front, type: chair1, position: [0.42, -0.78], yaw: 90}
  - {id: armchair-head, type: chair2, position: [1.25, 0.05], yaw: 180}
  - {id: chair-left-back, type: chair1, position: [-0.30, 0.88], yaw: -90}
  - {id: chair-on-table, type: chair1, position: [-0.2, -0.1, 0.75], yaw: 30}
  - {id: chair-turned-away, type: chair1, position: [-1.1, 0.0], yaw: 180}
  - {id: rack, type: rack, position: [0.5, 2.2], yaw: 0}
