"""Classification of colour regions into baufix object labels.

Colour narrows the choice (the kit's colours per kind, :data:`parts.KIND_COLOURS`), shape
decides among what is left: a cube is a compact square with its threaded hole, a felly a
curved, concave band, a bolt a head with a shaft (a "T" or a nail), a rhomb-nut a
rhombus. Every candidate gets a score from a few scale-invariant features; the scores are
normalised into a confidence and the runners-up are kept as ranked ``alternatives``
(thesis 3.3.3: a cube and a felly are easily confused, so both are kept when unsure).

Examples
--------
>>> f = dict(elongation=1.02, solidity=0.97, extent=0.95, holes=1, aspect=1.02,
...          compactness=0.85, filled_area=600.0, area=560)
>>> classify_region("red", f)[0]
'CUBE'
"""
from __future__ import annotations

import math

from . import parts as P

#: probability kept for the other reading of an unsure cube/felly
MIN_CONFUSION = 0.15
CANDIDATES = {c: [k for k, cols in P.KIND_COLOURS.items() if c in cols] for c in P.PALETTE}


#: widening of all the feature tolerances (the Gaussians were read off clean renders;
#: real images and occlusion spread the features)
SPREAD = 1.5
#: a bolt shows no hole: a region with one is a cube (or a bar) more likely
HOLE_PENALTY = 2.0


def _gauss(x, mu, sd):
    return -0.5 * ((x - mu) / (sd * SPREAD)) ** 2


def _scores(label: str, f: dict) -> float:
    """Log score of ``label`` for the features ``f`` (higher is better)."""
    e = math.log(max(f["elongation"], 1.0))
    sol, ext, holes = f["solidity"], f["extent"], f["holes"]
    tp = math.log(max(f.get("taper", 1.0), 1.0))
    if label == "CUBE":
        return (_gauss(e, 0.0, 0.12) + _gauss(min(sol, 0.97), 0.97, 0.04)
                + _gauss(min(ext, 0.92), 0.92, 0.06) + (2.0 if holes >= 1 else -1.0))
    if label == "FELLY":
        return (_gauss(e, math.log(4.1), 0.2) + _gauss(sol, 0.79, 0.05)
                + _gauss(ext, 0.63, 0.07) + _gauss(tp, 0.0, 0.15) - (2.0 if holes else 0.0))
    if label == "BOLT":
        dome = (_gauss(e, math.log(2.4), 0.3) + _gauss(min(sol, 0.95), 0.95, 0.04)
                + _gauss(ext, 0.76, 0.06) + _gauss(tp, 0.0, 0.2))
        tee = (_gauss(e, math.log(1.46), 0.12) + _gauss(sol, 0.84, 0.05)
               + _gauss(ext, 0.61, 0.05))
        nail = (_gauss(e, math.log(6.0), 0.5) + _gauss(sol, 0.59, 0.06)
                + _gauss(ext, 0.39, 0.06) + _gauss(tp, math.log(2.67), 0.15))
        return max(dome, tee, nail) - (HOLE_PENALTY if holes else 0.0)
    if label == "RNUT":
        return (_gauss(e, math.log(2.2), 0.15) + _gauss(min(sol, 0.95), 0.95, 0.04)
                + _gauss(ext, 0.58, 0.05) + _gauss(tp, 0.0, 0.15))
    if label == "RING":
        return _gauss(e, math.log(4.5), 0.5) + _gauss(min(sol, 0.92), 0.92, 0.08)
    if label == "BAR":
        return _gauss(min(sol, 0.95), 0.95, 0.1) + (0.0 if e > math.log(2.5) else -2.0)
    if label == "SOCKET":
        return _gauss(sol, 0.87, 0.1)
    return -10.0


def classify_region(colour: str | None, f: dict):
    """Label a region of colour class ``colour`` with features ``f``.

    Returns
    -------
    label : str
        One of BOLT, CUBE, RNUT, BAR, RING, FELLY, SOCKET, UNKNOWN, SHADOW.
    confidence : float in (0, 1]
    alternatives : list of (label, probability), best first, the chosen label excluded,
        only those with probability >= 0.05.
    """
    if colour == "shadow":
        return "SHADOW", 0.8, []
    cands = CANDIDATES.get(colour or "", [])
    if not cands:
        return "UNKNOWN", 0.5, []
    scores = {k: _scores(k, f) for k in cands}
    best = max(scores.values())
    if best < -12.0:      # nothing of this colour looks like this
        ranked = sorted(scores, key=lambda k: -scores[k])
        return "UNKNOWN", 0.5, [(k, 0.5 / len(ranked)) for k in ranked]
    z = {k: math.exp(v - best) for k, v in scores.items()}
    tot = sum(z.values())
    ranked = sorted(cands, key=lambda k: (-z[k], k))
    label = ranked[0]
    prob = {k: z[k] / tot for k in ranked}
    # cube and felly are easily confused (thesis 3.3.3, Fig. 3.25): a red "cube" whose
    # threaded hole is not seen, or a red "felly" that is not clearly curved, keeps the
    # other reading as an alternative
    other = {"CUBE": "FELLY", "FELLY": "CUBE"}.get(label)
    if other in prob and ((label == "CUBE" and f["holes"] == 0)
                          or (label == "FELLY" and f["solidity"] > 0.86)):
        if prob[other] < MIN_CONFUSION:
            prob[label] -= MIN_CONFUSION - prob[other]
            prob[other] = MIN_CONFUSION
    ranked = sorted(cands, key=lambda k: (-prob[k], k))
    alts = [(k, prob[k]) for k in ranked[1:] if prob[k] >= 0.05]
    return label, prob[label], alts
