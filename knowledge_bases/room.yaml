name: room
description: >
  The room model of thesis 3.4.1, Fig. 3.26: a ROOM-SCENE is a space providing part (a room,
  or a room scene with some furniture in it) and a space consuming part (a table scene, a
  shelf scene). A SHELF-SCENE is a carrier part (a rack, or a shelf scene) and a carried part;
  a carried part is a space providing part (a shelf, or a carried part) and a space consuming
  part (a book). Table scenes as in 3.4.2. Parsing is bottom-up with the same functions as the
  furniture KB: shelves and tables start parses, a scene grows by the nearest item with an
  unused virtual mating feature in range, and a scene that cannot grow becomes the later part
  of a larger whole (a carried part finds its rack, a finished scene its room); scenes sharing
  an item are conjoined.
goal: ROOM-SCENE
modules: [furniture]

control:
  strategy: bottom-up
  conjoin: true
  fallback: false
  start: {function: furniture.start, args: {concepts: [SHELF, TABLE-PART]}}
  candidates: furniture.mating_candidates
  roles: furniture.roles
  goal_condition: furniture.goal
  unexplained_cost: 0      # items in no scene (an empty shelf, a book on a table) are no error
  max_nodes: 20000

concepts:
  ROOM-SCENE:
    specializes: SPACE-PROVIDING-PART
    parts: [{concept: SPACE-PROVIDING-PART, expand: false},
            {concept: SPACE-CONSUMING-PART, expand: false}]
    hooks: {candidates: furniture.containing}
    attributes:
      used: {function: furniture.used_features}
    restrictions:
      - name: in the room
        function: furniture.inside
        args: {concept: ROOM}
  SPACE-PROVIDING-PART: {abstract: true, description: "ROOM | ROOM-SCENE"}
  SPACE-CONSUMING-PART: {abstract: true, description: "TABLE-SCENE | SHELF-SCENE"}
  ROOM: {primitive: true, specializes: SPACE-PROVIDING-PART}

  TABLE-SCENE:
    specializes: [TABLE-PART, SPACE-CONSUMING-PART]
    modalities:
      - name: table and chair
        parts: [{concept: TABLE-PART, expand: false}, {concept: CHAIR-PART, expand: false}]
      - name: two tables
        parts: [{concept: TABLE-PART, expand: false},
                {role: "TABLE-PART#2", concept: TABLE-PART, expand: false}]
    attributes: &joined
      link: {function: furniture.link}
      used: {function: furniture.used_features}
      distance: "link.distance"
    restrictions: &in_range
      - name: features in range
        function: furniture.in_range
  TABLE-PART: {abstract: true, description: "TABLE-SCENE | TABLE1 | TABLE2"}
  CHAIR-PART: {abstract: true, description: "CHAIR1 | CHAIR2"}
  TABLE1: {primitive: true, specializes: TABLE-PART}
  TABLE2: {primitive: true, specializes: TABLE-PART}
  CHAIR1: {primitive: true, specializes: CHAIR-PART}
  CHAIR2: {primitive: true, specializes: CHAIR-PART}

  SHELF-SCENE:
    specializes: [CARRIER-PART, SPACE-CONSUMING-PART]
    parts: [{concept: CARRIER-PART, expand: false}, {concept: CARRIED-PART, expand: false}]
    attributes: *joined
    restrictions: *in_range
  CARRIER-PART: {abstract: true, description: "RACK | SHELF-SCENE"}
  RACK: {primitive: true, specializes: CARRIER-PART}
  CARRIED-PART:
    description: a shelf with the items it carries
    specializes: C-SPC-PROV-PRT
    parts: [{concept: C-SPC-PROV-PRT, expand: false}, {concept: C-SPC-CONS-PRT, expand: false}]
    attributes: *joined
    restrictions: *in_range
  C-SPC-PROV-PRT: {abstract: true, description: "SHELF | CARRIED-PART"}
  C-SPC-CONS-PRT: {abstract: true, description: "BOOK | ..."}
  SHELF: {primitive: true, specializes: C-SPC-PROV-PRT}
  BOOK: {primitive: true, specializes: C-SPC-CONS-PRT}
  OTHER-FURNITURE: {primitive: true, description: "a piece of furniture no scene uses (drawn, never parsed)"}

data:
  range: 0.3
  mates:
    place: [front, place]    # tables and chairs (3.4.2)
    bracket: [mount]         # a rack's bracket carries a shelf's mount
    surface: [base]          # a shelf's surface carries a book's base
  colour_by: [TABLE-SCENE, SHELF-SCENE]   # the report colours items by these sub-scenes
  types: &types
    room:
      concept: ROOM
      shape: floor
      size: [6.0, 4.5, 2.6]
    table1:
      concept: TABLE1
      shape: table
      size: [1.6, 0.9, 0.75]
      features:
        - {name: left-front,  kind: place, at: [0.4, -0.5, 0.45]}
        - {name: left-back,   kind: place, at: [-0.4, -0.5, 0.45]}
        - {name: right-front, kind: place, at: [0.4, 0.5, 0.45]}
        - {name: right-back,  kind: place, at: [-0.4, 0.5, 0.45]}
        - {name: head,        kind: place, at: [0.85, 0.0, 0.45]}
        - {name: foot,        kind: place, at: [-0.85, 0.0, 0.45]}
    table2:
      concept: TABLE2
      shape: table
      size: [0.9, 0.9, 0.72]
      features:
        - {name: east,  kind: place, at: [0.5, 0.0, 0.45]}
        - {name: north, kind: place, at: [0.0, 0.5, 0.45]}
        - {name: west,  kind: place, at: [-0.5, 0.0, 0.45]}
        - {name: south, kind: place, at: [0.0, -0.5, 0.45]}
    chair1:
      concept: CHAIR1
      shape: chair
      size: [0.45, 0.45, 0.9]
      features: [{name: front, kind: front, at: [0.25, 0.0, 0.45]}]
    chair2:
      concept: CHAIR2
      shape: chair
      size: [0.6, 0.6, 0.85]
      features: [{name: front, kind: front, at: [0.32, 0.0, 0.42]}]
    rack:
      concept: RACK
      shape: rack
      size: [0.9, 0.35, 1.8]
      features:
        - {name: level-1, kind: bracket, at: [0.0, 0.0, 0.45]}
        - {name: level-2, kind: bracket, at: [0.0, 0.0, 0.9]}
        - {name: level-3, kind: bracket, at: [0.0, 0.0, 1.35]}
    shelf:
      concept: SHELF
      shape: box
      size: [0.84, 0.33, 0.03]
      features:
        - {name: mount, kind: mount, at: [0.0, 0.0, 0.0]}
        - {name: slot-1, kind: surface, at: [-0.32, 0.0, 0.03]}
        - {name: slot-2, kind: surface, at: [-0.16, 0.0, 0.03]}
        - {name: slot-3, kind: surface, at: [0.0, 0.0, 0.03]}
        - {name: slot-4, kind: surface, at: [0.16, 0.0, 0.03]}
        - {name: slot-5, kind: surface, at: [0.32, 0.0, 0.03]}
    book:
      concept: BOOK
      shape: box
      size: [0.04, 0.16, 0.23]
      features: [{name: base, kind: base, at: [0.0, 0.0, 0.0]}]
    sofa: {concept: OTHER-FURNITURE, shape: box, size: [1.9, 0.85, 0.8]}
    lamp: {concept: OTHER-FURNITURE, shape: box, size: [0.3, 0.3, 1.6]}

hooks:
  reader: {function: furniture.read_scene, args: {types: *types}}
  report: furniture.write_report
