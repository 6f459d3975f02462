"""The gap between the two arms of a full arch, where folding brings them together.

On the half arch a self contact is the arch reaching the symmetry axis, where
its mirror image lies (half_arch.py). The full arch has no mirror: its arms
meet wherever they meet, and comparing the tips' abscissae is not enough. A
rolled tail curls up off the substrate, so one tip can pass over the other
without touching it. The gap here is the distance between the two arms as
curves, with a sign that turns negative once they cross:

* Each arm is sampled from the load point to its tip with its tangent
  (exact, from theta), and read between the samples as a cubic Hermite curve.
  That is O(h^4) accurate, ~1e-10 at the default sampling.
* Pairs of points closer along the rod than ``S_NEAR`` through the load point
  are left out. The arms meet there by construction. Bringing such a pair
  together would take a curvature of order 2 pi / S_NEAR ~ 12.
* Arms farther apart than two sample spacings cannot cross (nor can their
  polylines): the sampled distance is the gap. Only nearer, the closest pair
  is refined by Newton's method on the squared distance over the two curves,
  from each local minimum of the sampled distances within two spacings of
  the nearest (the closest pair's nearest samples need not be the nearest
  sampled pair). Each parameter is clamped to its arm, so a tip is a
  candidate like any other point.
* Where the curves cross, the refined distance is 0 (to round-off): Newton on
  the squared distance converges to the crossing. Otherwise the arms may
  still cross elsewhere, and this is decided on the two polylines, with the
  refined pair inserted as vertices. Then the polylines pass through the
  exact closest points, and near the touch they cross just where the curves
  do (for a transversal approach), not a chord's sagitta, O(h^2), earlier
  or later.
* At a grazing approach the chords can still cross a sagitta before the
  curves do, away from the closest pair. So a crossing of the polylines
  counts only where Newton on a(sig) = b(tau), started from the chords'
  crossing, finds the curves' own; otherwise the arms are apart, by the
  refined distance.

The gap is the refined distance while the arms are apart, and minus a
penetration depth once they cross: the largest distance from the other arm of
the vertices between the crossings (or between a crossing and a tip), on the
arm where it is smaller (a tip that crossed leaves the other arm crossed once
too).
Only its sign locates the contact, so the event is located by bisection
(``Event.bisect``): at the first crossing the magnitude is the sampling's,
not the curves'.
"""
from __future__ import annotations

import numpy as np

S_NEAR = 0.5      # pairs closer than this along the rod, through the load point, are skipped
NEWTON_ITERS = 12
CROSS_ITERS = 30  # Newton on a(sig) = b(tau): quadratic once near a crossing
TOUCH = 1e-12     # a refined distance this small is a crossing: Newton converges to it there
FLAT = 1e-12      # a sample this close to the substrate lies on it (a lying stretch is exact)
TOUCH_DEPTH = 1e-300   # the depth arm_gap gives a touch whose polylines do not cross yet


class Arm:
    """One arm, from the load point (s = 0) to its tip: samples, tangents and the
    cubic Hermite curve through them."""

    def __init__(self, s, x, z, tx, tz):
        keep = np.concatenate([[True], np.diff(s) > 0])     # a repeated sample is dropped
        self.s, self.p, self.t = s[keep], np.column_stack([x, z])[keep], \
            np.column_stack([tx, tz])[keep]

    def at(self, sig):
        """Position, first and second derivative of the Hermite curve at sig."""
        s = self.s
        sig = min(max(sig, s[0]), s[-1])
        k = int(np.clip(np.searchsorted(s, sig) - 1, 0, len(s) - 2))
        h = s[k + 1] - s[k]
        v = (sig - s[k]) / h
        p0, p1, m0, m1 = self.p[k], self.p[k + 1], h * self.t[k], h * self.t[k + 1]
        b = (2 * v ** 3 - 3 * v ** 2 + 1, v ** 3 - 2 * v ** 2 + v, -2 * v ** 3 + 3 * v ** 2,
             v ** 3 - v ** 2)
        db = (6 * v ** 2 - 6 * v, 3 * v ** 2 - 4 * v + 1, -6 * v ** 2 + 6 * v, 3 * v ** 2 - 2 * v)
        ddb = (12 * v - 6, 6 * v - 4, -12 * v + 6, 6 * v - 2)
        pos = b[0] * p0 + b[1] * m0 + b[2] * p1 + b[3] * m1
        d1 = (db[0] * p0 + db[1] * m0 + db[2] * p1 + db[3] * m1) / h
        d2 = (ddb[0] * p0 + ddb[1] * m0 + ddb[2] * p1 + ddb[3] * m1) / h ** 2
        return pos, d1, d2


def _closest(a: Arm, b: Arm, i: int, j: int):
    """Newton on |a(sig) - b(tau)|^2 / 2 from the samples (i, j), each parameter
    clamped to its arm; a clamped one drops out of the step."""
    sig, tau = a.s[i], b.s[j]
    for _ in range(NEWTON_ITERS):
        pa, da, dda = a.at(sig)
        pb, db, ddb = b.at(tau)
        r = pa - pb
        g = np.array([r @ da, -(r @ db)])
        H = np.array([[da @ da + r @ dda, -(da @ db)], [-(da @ db), db @ db - r @ ddb]])
        free = np.array([True, True])
        for k, (v, lo, hi) in enumerate(((sig, a.s[0], a.s[-1]), (tau, b.s[0], b.s[-1]))):
            # at a bound with the gradient pushing outward, the parameter stays there
            if (v <= lo and g[k] > 0) or (v >= hi and g[k] < 0):
                free[k] = False
        step = np.zeros(2)
        if free.any():
            Hf = H[np.ix_(free, free)]
            try:
                sf = -np.linalg.solve(Hf, g[free])
            except np.linalg.LinAlgError:
                sf = -g[free]
            if np.any(np.linalg.eigvalsh(Hf) <= 0):       # not a minimum's basin: descend
                sf = -g[free] / max(np.abs(np.diag(Hf)).max(), 1.0)
            step[free] = sf
        # steps no longer than two sample spacings keep Newton local
        lim = 2 * max(a.s[1] - a.s[0], b.s[1] - b.s[0])
        step = np.clip(step, -lim, lim)
        sig = min(max(sig + step[0], a.s[0]), a.s[-1])
        tau = min(max(tau + step[1], b.s[0]), b.s[-1])
        if np.all(np.abs(step) <= 1e-14):
            break
    return sig, tau, float(np.linalg.norm(a.at(sig)[0] - b.at(tau)[0]))


def _basins(D2, reach):
    """Where to start ``_closest``: the local minima of the sampled squared
    distances D2 within ``reach`` (their square root), nearest first. The
    closest pair's nearest samples are within half a spacing of it on each arm,
    so within the nearest sampled distance plus both spacings; but they need not
    be the nearest sampled pair. Two tips passing each other on the substrate
    each lie near the other's arm: a 168.8 deg arch's right tip had crossed the
    left arm at 0.7 deg, while the nearest samples were the left tip's and
    Newton from them found its own minimum, 1.8e-3 apart."""
    near = D2 <= reach * reach
    P = np.pad(D2, 1, constant_values=np.inf)
    n, m = D2.shape
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                near &= D2 <= P[1 + di:1 + di + n, 1 + dj:1 + dj + m]
    ii, jj = np.nonzero(near)
    order = np.argsort(D2[ii, jj], kind="stable")
    return list(zip(ii[order].tolist(), jj[order].tolist()))


def _spacing(arm: Arm) -> float:
    return float(np.max(np.linalg.norm(np.diff(arm.p, axis=0), axis=1)))


def _insert(arm: Arm, sig):
    """The arm's polyline with the curve's point at sig added as a vertex."""
    k = int(np.searchsorted(arm.s, sig))
    if k < len(arm.s) and abs(arm.s[k] - sig) <= 1e-15:
        return arm.s, arm.p
    return np.insert(arm.s, k, sig), np.insert(arm.p, k, arm.at(sig)[0], axis=0)


def _cross(o, p, q):
    return (p[..., 0] - o[..., 0]) * (q[..., 1] - o[..., 1]) \
        - (p[..., 1] - o[..., 1]) * (q[..., 0] - o[..., 0])


def _crossings(sa, pa, sb, pb):
    """Index pairs (i, j) of polyline segments a_i a_i+1 and b_j b_j+1 that cross
    (sides half-open), among the pairs far enough apart along the rod."""
    A0, A1 = pa[:-1, None, :], pa[1:, None, :]
    B0, B1 = pb[None, :-1, :], pb[None, 1:, :]
    d1, d2 = _cross(A0, A1, B0), _cross(A0, A1, B1)
    d3, d4 = _cross(B0, B1, A0), _cross(B0, B1, A1)
    # half-open sides (zero counts as negative): a vertex lying on the other
    # polyline is a crossing of exactly one of its two segments
    hit = ((d1 > 0) != (d2 > 0)) & ((d3 > 0) != (d4 > 0))
    hit &= (sa[1:, None] + sb[None, 1:]) >= S_NEAR
    return np.argwhere(hit)


def _curves_cross(a: Arm, b: Arm, start) -> bool:
    """Whether the curves cross near ``start`` (the parameters where their chords
    cross): Newton on a(sig) = b(tau), each parameter kept on its arm. A grazing
    crossing lies up to ~sagitta / angle along the arms from the chords'."""
    sig, tau = start
    lim = 2 * max(a.s[1] - a.s[0], b.s[1] - b.s[0])
    for _ in range(CROSS_ITERS):
        pa, da, _ = a.at(sig)
        pb, db, _ = b.at(tau)
        r = pa - pb
        if np.linalg.norm(r) <= TOUCH:
            return True
        J = np.column_stack([da, -db])
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            return False
        step = np.clip(step, -lim, lim)
        sig = min(max(sig + step[0], a.s[0]), a.s[-1])
        tau = min(max(tau + step[1], b.s[0]), b.s[-1])
    return bool(np.linalg.norm(a.at(sig)[0] - b.at(tau)[0]) <= TOUCH)


def _chords_cross(sa, pa, sb, pb, i, j):
    """The arc-length parameters where the chords a_i a_i+1 and b_j b_j+1 cross."""
    da, db, w = pa[i + 1] - pa[i], pb[j + 1] - pb[j], pb[j] - pa[i]
    den = da[0] * db[1] - da[1] * db[0]
    ta = (w[0] * db[1] - w[1] * db[0]) / den
    tb = (w[0] * da[1] - w[1] * da[0]) / den
    return (sa[i] + ta * (sa[i + 1] - sa[i]), sb[j] + tb * (sb[j + 1] - sb[j]))


def _point_polyline_distance(pts, poly):
    """Distance of each point to the polyline."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    w = pts[:, None, :] - a[None, :, :]
    t = np.clip((w * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    d = w - t[..., None] * ab[None, :, :]
    return np.sqrt((d * d).sum(-1)).min(axis=1)


def _depth(s, p, other, idx):
    """Deepest penetration of the arm's vertices past the other arm: over the
    vertices between its first and second crossing, its third and fourth, ...,
    and from an odd last crossing to its tip."""
    # from the load point the arm starts on its own side: it is past the other
    # arm after an odd number of crossings
    idx = sorted(int(i) for i in idx) + [len(s) - 1]
    spans = [(idx[k] + 1, idx[k + 1] + 1) for k in range(0, len(idx) - 1, 2)]
    best = 0.0
    for lo, hi in spans:
        if hi > lo:
            best = max(best, float(_point_polyline_distance(p[lo:hi], other).max()))
    return best


def _where(left: Arm, right: Arm, sl, sr) -> dict:
    pos = 0.5 * (left.at(sl)[0] + right.at(sr)[0])
    return {"s_left": float(sl), "s_right": float(sr), "x": float(pos[0]), "y": float(pos[1])}


def arm_gap(left: Arm, right: Arm):
    """(gap, where): the signed gap between the arms (module docstring) and the
    closest or crossing pair, ``{"s_left", "s_right", "x", "y"}`` (arc lengths from
    the load point)."""
    D2 = (left.p[:, None, 0] - right.p[None, :, 0]) ** 2 \
        + (left.p[:, None, 1] - right.p[None, :, 1]) ** 2
    D2[(left.s[:, None] + right.s[None, :]) < S_NEAR] = np.inf
    i, j = np.unravel_index(int(np.argmin(D2)), D2.shape)
    sl, sr, dist = left.s[i], right.s[j], float(np.sqrt(D2[i, j]))
    # Two polyline segments that cross have vertices within half their lengths'
    # sum of each other, and the curves lie within a sagitta of the polylines:
    # farther apart than both spacings, the arms are clear, and the sampled
    # distance (an upper bound) is the gap. Most evaluations stop here.
    spacing = _spacing(left) + _spacing(right)
    if dist > spacing:
        return dist, _where(left, right, sl, sr)
    found = None
    for i, j in _basins(D2, dist + spacing):
        c = _closest(left, right, i, j)
        # Newton sliding toward the load point found no minimum in reach: the
        # closest pair is on the border of the pairs left out, not a contact
        if c[0] + c[1] >= S_NEAR and (found is None or c[2] < found[2]):
            found = c
    if found is not None:
        sl, sr, dist = found
    where = _where(left, right, sl, sr)
    if dist > TOUCH:
        # apart at the closest pair: crossed only if they cross elsewhere
        sa, pa = _insert(left, sl)
        sb, pb = _insert(right, sr)
        hits = _crossings(sa, pa, sb, pb)
        if not len(hits):
            return dist, where
        # they cross elsewhere: where is the crossing nearest the closest pair
        best, real = None, False
        for hi, hj in hits:
            ii = int(np.clip(np.searchsorted(left.s, sa[hi]), 0, len(left.s) - 1))
            jj = int(np.clip(np.searchsorted(right.s, sb[hj]), 0, len(right.s) - 1))
            c = _closest(left, right, ii, jj)
            if best is None or c[2] < best[2]:
                best = c
            real = (real or c[2] <= TOUCH
                    or _curves_cross(left, right, _chords_cross(sa, pa, sb, pb, hi, hj)))
        where = _where(left, right, best[0], best[1])
        if not real:
            # the chords cross within their sagitta where the arms meet at a grazing
            # angle, and the curves do not (yet): the refined distance is the gap
            return best[2], where
    else:
        # Newton has found a crossing (distance 0 to round-off)
        sa, pa, sb, pb = left.s, left.p, right.s, right.p
        hits = _crossings(sa, pa, sb, pb)
        if not len(hits):      # the polylines do not cross yet: just past the touch
            return -TOUCH_DEPTH, where
    # A tip that crossed the other arm leaves that arm crossed once too, and the
    # rest of it beyond is not "past" anything: the shallower arm is the measure.
    depth = min(_depth(sa, pa, pb, hits[:, 0]), _depth(sb, pb, pa, hits[:, 1]))
    return -max(depth, 1e-300), where


def arms_gap(left: Arm, right: Arm, s_e: float):
    """``arm_gap`` with the pair's arc lengths measured from the arch's centre, as a
    run reports them: (gap, {"s": [s_left, s_right], "x", "y"}), s_e the load point's."""
    g, w = arm_gap(left, right)
    return g, {"s": [float(s_e - w["s_left"]), float(s_e + w["s_right"])],
               "x": w["x"], "y": w["y"]}


def _flat_runs(s, x, z):
    """An arm's stretches lying on the substrate, as (x_min, x_max, s, x) each: runs
    of consecutive samples within FLAT of it."""
    on = np.concatenate([[0], (np.abs(np.asarray(z)) <= FLAT).astype(int), [0]])
    edges = np.flatnonzero(np.diff(on))          # each run's first index, then one past its last
    xs, ss = np.asarray(x), np.asarray(s)
    return [(xs[i:j].min(), xs[i:j].max(), ss[i:j], xs[i:j])
            for i, j in zip(edges[::2], edges[1::2])]


def flat_gap(left, right, s_e):
    """The two arms' nearest stretches lying on the substrate (a stretch may be one
    point, a held contact), and their distance along it, signed: plus the room
    between them while they are apart, minus how far one would move along it to
    clear the other once they overlap; (gap, where), the point reported midway
    between the stretches' near ends; None where an arm has none (or lies there
    through the load point, the indented point's own contact). Two rods on the
    substrate meet end to end, collinear. Their distance as curves (``arm_gap``)
    has no depth to turn negative by past the touch, so its sign can miss it: a
    130.9 deg hinged arch's right arm, held on the substrate at a point, slid
    onto its left hinge's lying rod within one step at tol 1e-9. Short of the
    touch it is no measure either: the held rod, tangent to the substrate, passes
    above the tip a distance beside its contact by only kappa distance^2 / 2,
    within TOUCH of it (a crossing) while the contact is 7e-7 short. ``left``,
    ``right``: (s, theta, x, z) from the load point, x in substrate coordinates."""
    if abs(left[3][0]) <= FLAT or abs(right[3][0]) <= FLAT:
        return None
    best = None
    for a1, b1, s1, x1 in _flat_runs(left[0], left[2], left[3]):
        for a2, b2, s2, x2 in _flat_runs(right[0], right[2], right[3]):
            gap = -min(b1 - a2, b2 - a1)
            if best is None or gap < best[0]:
                at = 0.5 * (max(a1, a2) + min(b1, b2))
                i, j = int(np.argmin(np.abs(x1 - at))), int(np.argmin(np.abs(x2 - at)))
                best = (gap, {"s": [float(s_e - s1[i]), float(s_e + s2[j])],
                              "x": float(at), "y": 0.0})
    return best
