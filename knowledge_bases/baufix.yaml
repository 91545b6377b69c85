# The baufix assembly model of Bauckhage (2002) as an Ernest knowledge base.
#
# Concepts, parts and modalities are the grammar of 3.1.1 (productions 3.1-3.8) with the
# MISC-NUT-PART case of A.2; the recursion of 3.5-3.8 (a sequence of miscellaneous parts)
# is a repeatable MISC-PART (min 0, no max). What a context-free grammar cannot say -- the
# states of mating features, how much a bolt carries, the thread direction, the search
# direction along the lines of bolted objects -- are attributes, restrictions and control
# hooks, functions of baufix_kb/functions.py.
name: baufix
description: Detection of bolted baufix assemblies in clusters of labeled image regions.
goal: ASSEMBLY
modules: [baufix]
control:
  strategy: bottom-up
  conjoin: true                  # the discourse strategy of 3.2.2 (variant 'linear': 3.2.1)
  anchor: ASSEMBLY-ANCHOR
  candidates: baufix.next_object
  roles: baufix.roles
  goal_condition: ernest.all_primitives_examined
  fallback: true
  keep_first: true               # a chain ends at its nut unless what follows is explained no other way
  unexplained_cost: 1.0
  root_cost: 0.5                 # one assembly explains a cluster better than several
  cost_resolution: 0.1           # recognition confidences rank solutions, they do not reorder the search
  max_nodes: 4000
  alternatives: 8                # competing labelings tried per cluster (Fig. 3.25), best first
  variants:                      # the two parsing strategies, tried in this order
    discourse: {conjoin: true}                                      # 3.2.2
    linear: {conjoin: false, hook_args: {roles: {nut_role: true}}}  # 3.2.1
hooks:
  reader: baufix.read_scene
  datasets: baufix.cluster_datasets
  alternatives: baufix.alternative_labelings
  rank: baufix.rank_result
  report: baufix.write_report
  inputs: baufix.is_input        # which files of a folder a batch analyses (docs/batch.md)
  report_data: baufix.report_data  # the baufix sections of report.html (--html, docs/report.md)
data:
  # extent of each object along the bolt axis (docs/baufix-parts.md)
  axial_extent_mm: {BAR: 12, CUBE: 26, RNUT: 10, RING: 5, FELLY: 10, SOCKET: 14}
  # how much a bolt's thread carries, by bolt colour; a green bolt takes two cubes (Fig. 6.1(a))
  bolt_capacity_mm: {green: 52, default: 1000}
  # a bolt region longer than this many times its width shows its whole shaft: a loose bolt
  max_free_shaft_ratio: 2.2
concepts:
  ASSEMBLY-ANCHOR:
    description: Proposes start points for (sub)cluster analysis, and a fallback (3.2.2).
    primitive: true
    hooks:
      start: {function: baufix.anchor_start, args: {alternatives: 1}}
  ASSEMBLY:
    description: A bolted assembly (productions 3.1, 3.2 and A.2).
    modalities:
      - name: bolt misc* nut
        ordered: true
        parts:
          - {role: BOLT-PART, concept: BOLT-PART}
          - {role: MISC-PART, concept: MISC-PART, min: 0, max: null}
          - {role: NUT-PART, concept: NUT-PART}
      - name: bolt misc-nut (A.2)
        ordered: true
        parts:
          - {role: BOLT-PART, concept: BOLT-PART}
          - {role: MISC-NUT-PART, concept: MISC-NUT-PART}
    attributes:
      features: {function: baufix.mating_features}
      bolts: "len(features.chains)"
    restrictions:
      - {name: mating features free, function: baufix.features_free}
      - {name: bolt length, function: baufix.bolt_carries}
      - {name: thread direction, function: baufix.thread_direction}
    judgment: {function: baufix.assembly_judgment}
  BOLT-PART:
    description: Production 3.3.
    modalities:
      - parts: [BOLT]
      - parts: [{concept: ASSEMBLY, expand: false}]
  NUT-PART:
    description: Production 3.4.
    modalities:
      - parts: [CUBE]
      - parts: [RNUT]
      - parts: [{concept: ASSEMBLY, expand: false}]
  MISC-PART:
    description: Productions 3.5-3.8 (the sequence is the repeatable MISC-PART of ASSEMBLY).
    modalities:
      - parts: [BAR]
      - parts: [RING]
      - parts: [FELLY]
      - parts: [SOCKET]
      - parts: [{concept: ASSEMBLY, expand: false}]
  MISC-NUT-PART:
    description: An assembly contributing a misc and a nut feature to one connection (A.2).
    modalities:
      - parts: [{concept: ASSEMBLY, expand: false}]
  BOLT: {primitive: true}
  BAR: {primitive: true}
  RING: {primitive: true}
  FELLY: {primitive: true}
  SOCKET: {primitive: true}
  CUBE: {primitive: true}
  RNUT: {primitive: true}
  UNKNOWN: {primitive: true, description: A region elementary recognition could not label.}
