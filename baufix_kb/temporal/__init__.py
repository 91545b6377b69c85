"""Temporal context (thesis 3.3.2 and chapter 5): construction sequences with ground truth,
action detection from appearing and disappearing objects, fusion with assembly detection,
and the visual memory. ``docs/temporal.md`` describes all of it."""
