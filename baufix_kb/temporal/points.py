"""The comparison functions of the visual memory's image dimensions (thesis 5.2).

**Region clusters** (:func:`cluster_vector`, :func:`same_cluster`): a four-feature vector --
the number of objects, the number of object types, the compactness and the eccentricity of
the merged regions -- and the boolean ``s(v, v') = ∧ᵢ |vᵢ − v'ᵢ| ≤ 0.3 max(vᵢ, v'ᵢ)``.

**Interest points** (:func:`interest_points`): typed mating-feature positions found from the
regions alone (bolt heads, bar holes on the principal axis, the centres of cubes -- whose
holes are not known before parsing -- and the holes of rings, rhomb-nuts, fellies and
sockets). Two sets are compared by three cues and a 2-of-3 vote (:func:`vote`):

- :func:`gradient_descent_match` -- Fig. 5.3(a): both sets normalised to the unit square,
  an affine operator from the two farthest points of P0 and a type-equal pair of P1,
  then τ < τmax = 20 steps of gradient descent on ``E = 1/(2n) Σ ||x0ᵢ − A x1ᵢ||²`` over the
  n best aligned pairs (n = the multiset intersection of the types), stopping when
  ``E < θ = 0.05`` or when E improves by less than ε = 10⁻⁴; equal if ``E < θ``;
- :func:`hausdorff_match` -- the Hausdorff distance with the typed point distance
  ``d(p, p') = ||x − x'|| + d_T(t, t')`` in principal-axis coordinates (normalised to the
  unit square, the four reflections of the axes tried); equal if ``H < θ = 1.0``;
- :func:`type_count_match` -- ``n ≥ 0.7 n₀`` with ``n₀ ≤ n₁`` the smaller set's size.

``d_T(t, t') = 0`` if ``t = t'`` and ``√2`` otherwise (the text of the thesis is garbled
here; √2 is the diameter of the unit square: a wrong type costs as much as the largest
spatial distance; ``docs/decisions.md``).

>>> P = [((0.0, 0.0), "BOLT-HEAD"), ((10.0, 0.0), "BAR-HOLE"), ((20.0, 0.0), "BAR-HOLE"),
...      ((20.0, 10.0), "CUBE-CENTER")]
>>> Q = [((5 + 2 * y, 3 - 2 * x), t) for (x, y), t in P]       # turned, scaled, moved
>>> gradient_descent_match(P, Q)[0], hausdorff_match(P, Q)[0], type_count_match(P, Q)[0]
(True, True, True)
>>> vote(P, Q)["same"]
True
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np

TAU_MAX, THETA_GD, EPSILON = 20, 0.05, 1e-4
THETA_H = 1.0
TYPE_SHARE = 0.7
CLUSTER_TOLERANCE = 0.3
D_TYPE = math.sqrt(2.0)
#: type-equal pairs of P1 tried as the start of the descent (the most P0-like lengths first)
MAX_STARTS = 6

HOLE_KINDS = ("RNUT", "RING", "FELLY", "SOCKET")


# ------------------------------------------------------------------ interest points
def interest_points(regions: list) -> list:
    """Typed mating-feature positions of a cluster's regions: ``[((x, y), type), ...]``."""
    out = []
    for r in regions:
        f = r.get("features") or {}
        label = r.get("label")
        if label == "BOLT":
            head = f.get("head") or (r.get("axis") or [r["center"]])[0]
            out.append(((float(head[0]), float(head[1])), "BOLT-HEAD"))
        elif label == "BAR":
            for q in f.get("hole_positions") or []:
                out.append(((float(q[0]), float(q[1])), "BAR-HOLE"))
        elif label == "CUBE":
            c = r["center"]
            out.append(((float(c[0]), float(c[1])), "CUBE-CENTER"))
        elif label in HOLE_KINDS:
            c = f.get("hole") or r["center"]
            out.append(((float(c[0]), float(c[1])), f"{label}-HOLE"))
    return out


def _xy(P) -> np.ndarray:
    return np.array([p[0] for p in P], float).reshape(-1, 2)


def _types(P) -> list:
    return [p[1] for p in P]


def type_overlap(P0, P1) -> int:
    """n = |P0,T ∩ P1,T|, the multiset intersection of the point types."""
    return sum((Counter(_types(P0)) & Counter(_types(P1))).values())


def unit_square(X: np.ndarray) -> np.ndarray:
    """Coordinates moved and scaled (one factor) into the unit square."""
    lo = X.min(axis=0)
    span = float((X.max(axis=0) - lo).max()) or 1.0
    return (X - lo) / span


def typed_distances(X0, T0, X1, T1) -> np.ndarray:
    """The matrix of d(p, p') = ||x − x'|| + d_T(t, t')."""
    from scipy.spatial.distance import cdist
    D = cdist(X0, X1)
    D += D_TYPE * (np.array(T0)[:, None] != np.array(T1)[None, :])
    return D


def _align(X0, T0, Y1, T1, n):
    """n pairs, greedily by increasing d: index arrays (i into P0, j into A(P1))."""
    D = typed_distances(X0, T0, Y1, T1)
    order = np.argsort(D, axis=None, kind="stable")
    rows, cols = np.divmod(order, D.shape[1])
    used0 = np.zeros(D.shape[0], bool)
    used1 = np.zeros(D.shape[1], bool)
    I, J = [], []
    for i, j in zip(rows.tolist(), cols.tolist()):
        if used0[i] or used1[j]:
            continue
        used0[i] = used1[j] = True
        I.append(i)
        J.append(j)
        if len(I) == n:
            break
    return np.array(I, int), np.array(J, int)


def _initial_operator(X0, T0, X1, T1):
    """A 2x2 operator (and offsets) mapping a type-equal pair of P1 onto the two farthest
    points of P0; the candidates (each pair, both ways) tried, the best aligned kept."""
    from scipy.spatial.distance import pdist, squareform
    D0 = squareform(pdist(X0))
    a, b = divmod(int(np.argmax(D0)), len(X0))
    v0 = X0[b] - X0[a]
    cands = [(i, j) for i in range(len(X1)) for j in range(len(X1))
             if i != j and T1[i] == T0[a] and T1[j] == T0[b]]
    # both sets are in the unit square: a pair of another view of P0 is about as long
    L0 = float(np.hypot(*v0))
    cands.sort(key=lambda ij: (abs(float(np.hypot(*(X1[ij[1]] - X1[ij[0]]))) - L0), ij))
    ops = []
    for i, j in cands[:MAX_STARTS]:
        v1 = X1[j] - X1[i]
        n1 = float(v1 @ v1)
        if n1 < 1e-12:
            continue
        # the similarity (rotation + scale) taking v1 to v0: an affine operator of 4 unknowns
        c = float(v0 @ v1) / n1
        s = float(v1[0] * v0[1] - v1[1] * v0[0]) / n1
        A = np.array([[c, -s], [s, c]])
        t = X0[a] - A @ X1[i]
        ops.append((A, t))
    if not ops:
        ops.append((np.eye(2), X0.mean(axis=0) - X1.mean(axis=0)))
    return ops


def _error(X0, T0, X1, T1, A, t, n):
    Y = X1 @ A.T + t
    I, J = _align(X0, T0, Y, T1, n)
    R = X0[I] - Y[J]
    return float((R ** 2).sum() / (2 * len(I))), I, J


def gradient_descent_match(P0, P1, tau_max=TAU_MAX, theta=THETA_GD, eps=EPSILON):
    """(equal, E) by the gradient descent method of Fig. 5.3(a)."""
    if not P0 or not P1:
        return False, math.inf
    n = type_overlap(P0, P1)
    if n == 0:
        return False, math.inf
    X0, X1 = unit_square(_xy(P0)), unit_square(_xy(P1))
    T0, T1 = _types(P0), _types(P1)
    best = None
    for A, t in _initial_operator(X0, T0, X1, T1):
        E, I, J = _error(X0, T0, X1, T1, A, t, n)
        if best is None or E < best[0]:
            best = (E, A, t)
    E_prev, A, t = best
    E = E_prev
    for _tau in range(1, tau_max):
        E, I, J = _error(X0, T0, X1, T1, A, t, n)
        if E < theta:
            break
        if _tau > 1 and E_prev - E < eps:
            break
        # ∂E/∂A and ∂E/∂t of E = 1/(2n) Σ ||x0 − (A x1 + t)||²
        R = X0[I] - (X1[J] @ A.T + t)
        gA = -(R.T @ X1[J]) / len(I)
        gt = -R.sum(axis=0) / len(I)
        A = A - gA
        t = t - gt
        E_prev = E
    E = min(E, _error(X0, T0, X1, T1, A, t, n)[0])
    return E < theta, E


def principal_axes(X: np.ndarray) -> np.ndarray:
    """Coordinates in the principal axes of the set (centred, rotated), then into the unit
    square."""
    C = X - X.mean(axis=0)
    if len(X) < 2:
        return C
    w, V = np.linalg.eigh(np.cov(C.T) + 1e-12 * np.eye(2))
    Y = C @ V[:, ::-1]
    span = float(np.ptp(Y, axis=0).max()) or 1.0
    return Y / span


def hausdorff(X0, T0, X1, T1) -> float:
    D = typed_distances(X0, T0, X1, T1)
    return float(max(D.min(axis=1).max(), D.min(axis=0).max()))


def hausdorff_match(P0, P1, theta=THETA_H):
    """(equal, H): Hausdorff distance with d in principal-axis coordinates."""
    if not P0 or not P1:
        return False, math.inf
    X0, X1 = principal_axes(_xy(P0)), principal_axes(_xy(P1))
    T0, T1 = _types(P0), _types(P1)
    H = min(hausdorff(X0, T0, X1 * np.array(f), T1) for f in ((1, 1), (1, -1), (-1, 1), (-1, -1)))
    return H < theta, H


def type_count_match(P0, P1, share=TYPE_SHARE):
    """(equal, n/n0): n ≥ 0.7 n0, n0 the smaller set's size."""
    n0 = min(len(P0), len(P1))
    if n0 == 0:
        return False, 0.0
    n = type_overlap(P0, P1)
    return n >= share * n0, n / n0


#: the thesis' thresholds (5.2) -- what the memory uses unless told otherwise
THESIS = {"E": THETA_GD, "H": THETA_H, "share": TYPE_SHARE}
#: thresholds estimated from 200 + 200 training pairs of rendered assemblies
#: (``benchmarks/temporal.py``; the vote with ≤ 3 % false positives there)
CALIBRATED = {"E": 0.00434, "H": 1.47, "share": 0.95}


def vote(P0, P1, thresholds: dict | None = None) -> dict:
    """The three cues and their 2-of-3 majority (``thresholds``: :data:`THESIS` by default,
    or e.g. :data:`CALIBRATED`)."""
    th = thresholds or THESIS
    gd, e = gradient_descent_match(P0, P1, theta=th["E"])
    h, H = hausdorff_match(P0, P1, theta=th["H"])
    tc, share = type_count_match(P0, P1, share=th["share"])
    return {"gradient_descent": gd, "E": e, "hausdorff": h, "H": H, "type_count": tc,
            "share": share, "same": (gd + h + tc) >= 2}


# ------------------------------------------------------------------ region clusters
def cluster_vector(regions: list, shape=None) -> list:
    """(number of objects, number of object types, compactness, eccentricity) of a cluster's
    regions; compactness 4πA/P² and eccentricity sqrt(1 − λmin/λmax) of the merged regions."""
    import cv2
    polys = [np.asarray(r["polygon"], float).reshape(-1, 2) for r in regions if r.get("polygon")]
    labels = [r["label"] for r in regions if r.get("label") not in ("SHADOW", "UNKNOWN")]
    if not polys:
        return [float(len(labels)), float(len(set(labels))), 0.0, 0.0]
    pts = np.concatenate(polys)
    lo = np.floor(pts.min(axis=0)).astype(int) - 3
    hi = np.ceil(pts.max(axis=0)).astype(int) + 3
    m = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    for q in polys:
        cv2.fillPoly(m, [np.round(q - lo).astype(np.int32)], 1)
    m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))   # merged regions
    cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    area = float(m.sum())
    perim = float(sum(cv2.arcLength(c, True) for c in cs)) or 1.0
    ys, xs = np.nonzero(m)
    ev = np.linalg.eigvalsh(np.cov(np.stack([xs, ys]).astype(float)) + 1e-9 * np.eye(2))
    ecc = math.sqrt(max(0.0, 1.0 - ev[0] / ev[1]))
    return [float(len(labels)), float(len(set(labels))), round(4 * math.pi * area / perim ** 2, 4),
            round(ecc, 4)]


def same_cluster(v, w, tolerance=CLUSTER_TOLERANCE) -> bool:
    """s(v, v') of 5.2: every feature within 30 % of the larger value.

    >>> same_cluster([5, 3, 0.4, 0.8], [5, 3, 0.35, 0.9]), same_cluster([5, 3, 0.4, 0.8], [8, 3, 0.4, 0.8])
    (True, False)
    """
    return all(abs(a - b) <= tolerance * max(a, b) for a, b in zip(v, w))
