# Action detection from appearing and disappearing objects (thesis 3.3.2, Fig. 3.20).
#
# The scene model: the objects on the table and two hands, each holding at most one object or
# one (partial) assembly. Each observed event -- an object `X` disappears from the table or
# appears on it -- is explained by the first rule (in this order) whose `event` is the event and
# whose `when` conditions hold for some binding of the hand variables (h, h1, h2: distinct
# hands, the one holding its content longer tried first). The rule's `effects` update the
# model and its `action` is recorded as a hypothesis; `then: again` explains the same event
# once more with the updated model (a Connect is never seen: it is concluded because there
# is no hand left for the next Pick, or because what appears is what both hands hold
# together). The interpreter is baufix_kb/temporal/actions.py; the conditions and effects
# it knows are listed there (CONDITIONS, EFFECTS).
format: ernest-action-rules
version: 1
hands: 2
roles:
  # mating features a hand's content offers (3.1.1): what Connect checks
  BOLT-PART: {has_open_bolt: true}
  MISC-PART: {kinds: [BAR, RING, FELLY, SOCKET], assembly_with: [BAR]}
  NUT-PART: {kinds: [CUBE, RNUT], assembly_with: [CUBE, RNUT]}
rules:
  - action: connect
    event: disappears
    when:
      - no_hand_empty: []
      - holds_role: [h1, [BOLT-PART]]
      - holds_role: [h2, [MISC-PART, NUT-PART]]
    effects:
      - join: [h1, h2]
    then: again
  - action: pick
    event: disappears
    when:
      - hand_empty: [h]
    effects:
      - take: [h, X]
  - action: connect
    event: appears
    when:
      - no_hand_empty: []
      - holds_role: [h1, [BOLT-PART]]
      - holds_role: [h2, [MISC-PART, NUT-PART]]
      - joined_matching: [h1, h2, X]
    effects:
      - join: [h1, h2]
    then: again
  - action: place
    event: appears
    when:
      - holds_matching: [h, X]
    effects:
      - put: [h, X]
  - action: introduce        # brought into the scene from outside (3.3.2 allows it)
    event: appears
    when: []
    effects:
      - add: [X]
  - action: remove           # taken out of view: breaks the restrictions of 3.3.2
    event: disappears
    when: []
    effects:
      - drop: [X]
