# Several tables (like Fig. 3.27(a)): two rectangular tables pushed together with chairs
# around them, a square table with two armchairs of its own, a lone table against the wall
# and a sofa. Parsing starts at the first table, attaches the second table and the chairs,
# restarts at the square table, and leaves the lone table and the sofa out.
scene: several-tables
items:
  - {id: t1, type: table1, position: [0.0, 0.0], yaw: 0}
  - {id: t2, type: table1, position: [0.0, 0.93], yaw: 0}
  - {id: c1, type: chair1, position: [0.40, -0.76], yaw: 90}
  - {id: c2, type: chair1, position: [-0.42, -0.77], yaw: 88}
  - {id: c3, type: chair1, position: [0.38, 1.70], yaw: -90}
  - {id: c4, type: chair1, position: [-0.40, 1.72], yaw: -92}
  - {id: c5, type: chair2, position: [1.22, 0.93], yaw: 180}
  - {id: t3, type: table2, position: [3.5, 0.5], yaw: 15}
  - {id: a1, type: chair2, position: [4.33, 0.73], yaw: 195}
  - {id: a2, type: chair2, position: [2.67, 0.27], yaw: 15}
  - {id: t4, type: table2, position: [-2.6, 3.0], yaw: 0}
  - {id: sofa, type: sofa, position: [2.0, 3.2], yaw: 180}
