# The difficulty classifier (thesis 6.2): the rules and output sets of difficulty_thesis.yaml,
# the input sets fitted by `ernest evaluate --fit` (docs/evaluation.md); `fit` says on what.
# Written by ernest evaluate --fit; regenerate rather than edit.
format: ernest-fuzzy-classifier
version: 1
name: baufix-difficulty
description: "Difficulty of assembly detection in a cluster of labeled regions (thesis 6.2), input sets fitted to a training set"
method: {and: min, implication: clip, aggregation: max, defuzzification: centroid}
inputs:
  P:
    description: number of visible parts in the cluster
    sets:
      few: [[4.4, 1], [9, 0]]
      some: [[4.4, 0], [9, 1], [15, 0]]
      many: [[9, 0], [15, 1]]
  B:
    description: number of visible bolts in the cluster
    sets:
      few: [[0, 1], [1, 1], [2, 0]]
      some: [[1, 0], [2, 1], [3, 1], [5, 0]]
      many: [[3, 0], [5, 1]]
  A:
    description: mean number of adjacent objects of a part of the cluster
    sets:
      few: [[0, 1], [1, 1], [2, 0]]
      some: [[1, 0], [3, 1], [4, 0]]
      many: [[3, 0], [5, 1]]
  O:
    description: "mean degree of perspective occlusion, 1 - mean visibility"
    sets:
      low: [[0.068, 1], [0.134, 0]]
      mean: [[0.068, 0], [0.134, 1], [0.237, 0]]
      high: [[0.134, 0], [0.237, 1]]
output:
  name: D
  range: [0, 1]
  sets:
    very easy: [[0, 1], [0.25, 0]]
    easy: [[0, 0], [0.25, 1], [0.5, 0]]
    medium: [[0.25, 0], [0.5, 1], [0.75, 0]]
    difficult: [[0.5, 0], [0.75, 1], [1, 0]]
    very difficult: [[0.75, 0], [1, 1]]
rules:
  - {name: r1, when: {P: few, B: few, A: few, O: low}, then: very easy}
  - {name: r2, when: {P: few, B: few, A: few, O: mean}, then: easy}
  - {name: r3, when: {P: few, B: few, A: some, O: low}, then: easy}
  - {name: r4, when: {P: few, B: few, A: some, O: mean}, then: easy}
  - {name: r5, when: {P: few, B: some, A: few, O: low}, then: easy}
  - {name: r6, when: {P: few, B: some, A: few, O: mean}, then: easy}
  - {name: r7, when: {P: few, B: some, A: some, O: low}, then: easy}
  - {name: r8, when: {P: few, B: some, A: some, O: mean}, then: medium}
  - {name: r9, when: {P: some, B: few, A: [few, some], O: [low, mean]}, then: easy}
  - {name: r10, when: {P: some, B: few, A: few, O: high}, then: medium}
  - {name: r11, when: {P: some, B: few, A: many, O: low}, then: medium}
  - {name: r12, when: {P: some, B: few, A: some, O: mean}, then: medium}
  - {name: r13, when: {P: few, B: few, A: few, O: high}, then: easy}
  - {name: r14, when: {P: few, B: few, A: some, O: high}, then: medium}
  - {name: r15, when: {P: few, B: few, A: many, O: low}, then: easy}
  - {name: r16, when: {P: few, B: few, A: many, O: mean}, then: medium}
  - {name: r17, when: {P: few, B: few, A: many, O: high}, then: medium}
  - {name: r18, when: {P: few, B: some, A: few, O: high}, then: medium}
  - {name: r19, when: {P: few, B: some, A: some, O: high}, then: medium}
  - {name: r20, when: {P: few, B: some, A: many, O: low}, then: medium}
  - {name: r21, when: {P: few, B: some, A: many, O: mean}, then: medium}
  - {name: r22, when: {P: few, B: some, A: many, O: high}, then: difficult}
  - {name: r23, when: {P: few, B: many, A: few, O: low}, then: easy}
  - {name: r24, when: {P: few, B: many, A: few, O: mean}, then: medium}
  - {name: r25, when: {P: few, B: many, A: few, O: high}, then: medium}
  - {name: r26, when: {P: few, B: many, A: some, O: low}, then: medium}
  - {name: r27, when: {P: few, B: many, A: some, O: mean}, then: medium}
  - {name: r28, when: {P: few, B: many, A: some, O: high}, then: difficult}
  - {name: r29, when: {P: few, B: many, A: many, O: low}, then: medium}
  - {name: r30, when: {P: few, B: many, A: many, O: mean}, then: difficult}
  - {name: r31, when: {P: few, B: many, A: many, O: high}, then: difficult}
  - {name: r32, when: {P: some, B: few, A: some, O: high}, then: medium}
  - {name: r33, when: {P: some, B: few, A: many, O: mean}, then: medium}
  - {name: r34, when: {P: some, B: few, A: many, O: high}, then: difficult}
  - {name: r35, when: {P: some, B: some, A: few, O: low}, then: easy}
  - {name: r36, when: {P: some, B: some, A: few, O: mean}, then: medium}
  - {name: r37, when: {P: some, B: some, A: few, O: high}, then: medium}
  - {name: r38, when: {P: some, B: some, A: some, O: low}, then: medium}
  - {name: r39, when: {P: some, B: some, A: some, O: mean}, then: medium}
  - {name: r40, when: {P: some, B: some, A: some, O: high}, then: difficult}
  - {name: r41, when: {P: some, B: some, A: many, O: low}, then: medium}
  - {name: r42, when: {P: some, B: some, A: many, O: mean}, then: difficult}
  - {name: r43, when: {P: some, B: some, A: many, O: high}, then: difficult}
  - {name: r44, when: {P: some, B: many, A: few, O: low}, then: medium}
  - {name: r45, when: {P: some, B: many, A: few, O: mean}, then: medium}
  - {name: r46, when: {P: some, B: many, A: few, O: high}, then: difficult}
  - {name: r47, when: {P: some, B: many, A: some, O: low}, then: medium}
  - {name: r48, when: {P: some, B: many, A: some, O: mean}, then: difficult}
  - {name: r49, when: {P: some, B: many, A: some, O: high}, then: difficult}
  - {name: r50, when: {P: some, B: many, A: many, O: low}, then: difficult}
  - {name: r51, when: {P: some, B: many, A: many, O: mean}, then: difficult}
  - {name: r52, when: {P: some, B: many, A: many, O: high}, then: very difficult}
  - {name: r53, when: {P: many, B: few, A: few, O: low}, then: easy}
  - {name: r54, when: {P: many, B: few, A: few, O: mean}, then: medium}
  - {name: r55, when: {P: many, B: few, A: few, O: high}, then: medium}
  - {name: r56, when: {P: many, B: few, A: some, O: low}, then: medium}
  - {name: r57, when: {P: many, B: few, A: some, O: mean}, then: medium}
  - {name: r58, when: {P: many, B: few, A: some, O: high}, then: difficult}
  - {name: r59, when: {P: many, B: few, A: many, O: low}, then: medium}
  - {name: r60, when: {P: many, B: few, A: many, O: mean}, then: difficult}
  - {name: r61, when: {P: many, B: few, A: many, O: high}, then: difficult}
  - {name: r62, when: {P: many, B: some, A: few, O: low}, then: medium}
  - {name: r63, when: {P: many, B: some, A: few, O: mean}, then: medium}
  - {name: r64, when: {P: many, B: some, A: few, O: high}, then: difficult}
  - {name: r65, when: {P: many, B: some, A: some, O: low}, then: medium}
  - {name: r66, when: {P: many, B: some, A: some, O: mean}, then: difficult}
  - {name: r67, when: {P: many, B: some, A: some, O: high}, then: difficult}
  - {name: r68, when: {P: many, B: some, A: many, O: low}, then: difficult}
  - {name: r69, when: {P: many, B: some, A: many, O: mean}, then: difficult}
  - {name: r70, when: {P: many, B: some, A: many, O: high}, then: very difficult}
  - {name: r71, when: {P: many, B: many, A: few, O: low}, then: medium}
  - {name: r72, when: {P: many, B: many, A: few, O: mean}, then: difficult}
  - {name: r73, when: {P: many, B: many, A: few, O: high}, then: difficult}
  - {name: r74, when: {P: many, B: many, A: some, O: low}, then: difficult}
  - {name: r75, when: {P: many, B: many, A: some, O: mean}, then: difficult}
  - {name: r76, when: {P: many, B: many, A: some, O: high}, then: very difficult}
  - {name: r77, when: {P: many, B: many, A: many, O: low}, then: difficult}
  - {name: r78, when: {P: many, B: many, A: many, O: mean}, then: very difficult}
  - {name: r79, when: {P: many, B: many, A: many, O: high}, then: very difficult}
fit: {base: difficulty_thesis.yaml, training: {renderer: flat, seeds: [700000, 700059], presets: [easy, hard, medium, very-hard], size: [640, 480]}, series: [corrected, real], auc: 0.7943, auc_base: 0.7285, levels: {P: [0.3, 0.6, 0.9], B: base, A: base, O: [0.4, 0.7, 0.95]}, clusters: 219, failures: 24}
