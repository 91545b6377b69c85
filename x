name: learned-assembly-grammar
description: Generated from a context-free grammar (App. C.1).
goal: ASSEMBLY
control: {strategy: top-down, candidates: ernest.sequential, goal_condition: ernest.all_primitives_used}
concepts:
  ASSEMBLY:
    modalities:
    - ordered: true
      parts:
      - {role: BOLT-PART, concept: BOLT-PART}
      - {role: NUT-PART, concept: NUT-PART}
    - ordered: true
      parts:
      - {role: BOLT-PART, concept: BOLT-PART}
      - {role: MISC-PART, concept: MISC-PART}
      - {role: NUT-PART, concept: NUT-PART}
  BOLT-PART:
    modalities:
    - ordered: true
      parts:
      - {role: BOLT, concept: BOLT}
  MISC-PART:
    modalities:
    - ordered: true
      parts:
      - {role: ASSEMBLY, concept: ASSEMBLY}
    - ordered: true
      parts:
      - {role: BAR, concept: BAR}
  NUT-PART:
    modalities:
    - ordered: true
      parts:
      - {role: ASSEMBLY, concept: ASSEMBLY}
    - ordered: true
      parts:
      - {role: CUBE, concept: CUBE}
  BAR: {primitive: true}
  BOLT: {primitive: true}
  CUBE: {primitive: true}
