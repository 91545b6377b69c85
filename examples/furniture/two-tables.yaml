# Two tables pushed together along their long sides, no chairs: TABLE-PART TABLE-PART.
scene: two-tables
items:
  - {id: t1, type: table1, position: [0.0, 0.0], yaw: 0}
  - {id: t2, type: table1, position: [0.0, 0.92], yaw: 0}
