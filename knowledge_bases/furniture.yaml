name: furniture
description: >
  Table scenes among 3-D furniture models (thesis 3.4.2, Fig. 3.27-3.28). The grammar
  TABLE-SCENE -> TABLE-PART CHAIR-PART | TABLE-PART TABLE-PART,
  TABLE-PART -> TABLE-SCENE | TABLE1 | TABLE2, CHAIR-PART -> CHAIR1 | CHAIR2
  as a semantic network: the alternatives of TABLE-PART and CHAIR-PART are specializations,
  the productions of TABLE-SCENE its modalities. Parsing is bottom-up as in the thesis: a
  table starts a parse, the nearest item with an unused virtual mating feature within range
  of an unused feature of the scene is attached, scenes sharing a table are conjoined, and
  parsing restarts at the other tables until every table has been examined.
goal: TABLE-SCENE
modules: [furniture]

control:
  strategy: bottom-up
  conjoin: true            # a table of an earlier scene may join a new one (X△Y, 3.2.2)
  fallback: false          # a table that finds nothing is given up by the engine ('drop')
  start: {function: furniture.start, args: {concepts: [TABLE-PART]}}
  candidates: furniture.mating_candidates
  roles: furniture.roles
  goal_condition: furniture.goal
  # Items outside every table scene (the chair on the table of Fig. 3.28) are no error of
  # the analysis, so they cost nothing; all judgments are 1, and among equal costs the
  # search expands the state that explains most items first: the greedy parse of 3.4.2.
  unexplained_cost: 0
  max_nodes: 20000

concepts:
  TABLE-SCENE:
    description: a group of furniture around tables (binary partitions, 3.4.2)
    specializes: TABLE-PART
    modalities:
      # parts are filled bottom-up only (by items or finished trees), never hypothesised
      # top-down: the data, not the model, say where a scene goes on
      - name: table and chair
        parts: [{concept: TABLE-PART, expand: false}, {concept: CHAIR-PART, expand: false}]
      - name: two tables
        parts: [{concept: TABLE-PART, expand: false},
                {role: "TABLE-PART#2", concept: TABLE-PART, expand: false}]
    attributes:
      link: {function: furniture.link}            # the pair of virtual features joining the parts
      used: {function: furniture.used_features}   # the state of the scene's virtual features
      distance: "link.distance"
    restrictions:
      - name: features in range
        function: furniture.in_range
  TABLE-PART: {abstract: true, description: "TABLE-PART -> TABLE-SCENE | TABLE1 | TABLE2"}
  CHAIR-PART: {abstract: true, description: "CHAIR-PART -> CHAIR1 | CHAIR2"}
  TABLE1: {primitive: true, specializes: TABLE-PART, description: a rectangular table}
  TABLE2: {primitive: true, specializes: TABLE-PART, description: a square table}
  CHAIR1: {primitive: true, specializes: CHAIR-PART, description: a chair}
  CHAIR2: {primitive: true, specializes: CHAIR-PART, description: an armchair}
  OTHER-FURNITURE: {primitive: true, description: "a piece of furniture no scene uses (drawn, never parsed)"}

data:
  range: 0.3               # metres: features farther apart do not mate
  mates:                   # feature kind -> kinds it mates with (symmetric)
    place: [front, place]  # a table's place takes a chair's front or another table's place
  # Object coordinates: x forward (a chair faces +x), y left, z up, origin at the centre of
  # the footprint on the floor; feature positions are for the nominal size and scale with
  # an item's own size. Green balls of Fig. 3.27(b) are 'place', red ones 'front'.
  types: &types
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
      features:
        - {name: front, kind: front, at: [0.25, 0.0, 0.45]}
    chair2:
      concept: CHAIR2
      shape: chair
      size: [0.6, 0.6, 0.85]
      features:
        - {name: front, kind: front, at: [0.32, 0.0, 0.42]}
    # pieces of furniture no table scene uses: drawn, never parsed (concept OTHER-FURNITURE)
    shelf: {concept: OTHER-FURNITURE, shape: box, size: [0.8, 0.3, 0.03]}
    rack:  {concept: OTHER-FURNITURE, shape: box, size: [0.9, 0.35, 1.8]}
    book:  {concept: OTHER-FURNITURE, shape: box, size: [0.15, 0.22, 0.03]}
    sofa:  {concept: OTHER-FURNITURE, shape: box, size: [1.9, 0.85, 0.8]}
    lamp:  {concept: OTHER-FURNITURE, shape: box, size: [0.3, 0.3, 1.6]}

# the reader gets the type table above (a YAML alias: the data are written once)
hooks:
  reader: {function: furniture.read_scene, args: {types: *types}}
  report: furniture.write_report
