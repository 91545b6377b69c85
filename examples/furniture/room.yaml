# A room (Fig. 3.26): a table scene, a rack carrying two shelves with books and an empty
# shelf, a book lying on the table and a lamp. Analyse with --kb room.
scene: room
description: one room with a table scene and a shelf scene
items:
  - {id: room, type: room, position: [2.5, 1.5], yaw: 0}
  - {id: table, type: table1, position: [1.5, 1.0], yaw: 0}
  - {id: chair-front, type: chair1, position: [1.92, 0.22], yaw: 90}
  - {id: armchair, type: chair2, position: [2.75, 1.05], yaw: 180}
  - {id: chair-back, type: chair1, position: [1.2, 1.88], yaw: -90}
  - {id: rack, type: rack, position: [4.5, 3.4], yaw: 0}
  - {id: shelf-low, type: shelf, position: [4.5, 3.4, 0.45], yaw: 0}
  - {id: shelf-mid, type: shelf, position: [4.5, 3.4, 0.9], yaw: 0}
  - {id: shelf-top, type: shelf, position: [4.5, 3.4, 1.35], yaw: 0}
  - {id: book-1, type: book, position: [4.2, 3.4, 0.48]}
  - {id: book-2, type: book, position: [4.35, 3.4, 0.48]}
  - {id: book-3, type: book, position: [4.52, 3.4, 0.48]}
  - {id: book-4, type: book, position: [4.66, 3.4, 0.93]}
  - {id: book-5, type: book, position: [4.8, 3.4, 0.93]}
  - {id: book-on-table, type: book, position: [1.3, 0.9, 0.75], yaw: 90}
  - {id: lamp, type: lamp, position: [0.0, 3.3]}
