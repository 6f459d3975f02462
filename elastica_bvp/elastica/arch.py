"""What the half- and full-arch models share: geometry, scaling, evaluation.

A model is a problem for the continuation engine (``scale``,
``residual_scale``, ``residual_jacobian``) plus the physics the protocol needs:
per-end observables (``fx_right``, ``fy_left``, ``dx_right``, ...), their
gradients in the unknowns, shapes, and contact gaps.

Each model owns its ends' modes (``stuck``, ``slip_out``, ... see supports.py);
``with_modes`` returns the same model under other boundary conditions, which is
how a mode switch restarts the continuation (COCO's "one segment per mode").
"""
from __future__ import annotations

import copy
import dataclasses

import numpy as np

from . import ode

DISPLACEMENT, FORCE = "displacement", "force"
FH_CAP = 10.0   # ~ the Euler loads pi^2/4 .. pi^2 of the flattened arch, in B/L^2


MIN_RTOL = ode.RTOL_FLOOR    # DOP853's floor, about 100 machine epsilons


def integrator_rtol(tol: float) -> float:
    """Integration tolerance for a requested tol: 100x tighter, so that the
    integration error does not count against the corrector's tolerance; not
    below DOP853's floor of 100 machine epsilons (tightened per shot where a
    shot amplifies it: ``ArchModel._shoot``)."""
    return max(1e-2 * tol, MIN_RTOL)


# A sample within this (relative) distance of the contact or end is that point's own
# sample, off by the round-off of the sums of piece lengths it was built from: its
# ratio would be round-off over round-off (a gap of -1e16 was seen), so it takes the
# ratio's limit instead. Any other sample that close (a shape of ~1e9 samples) would
# differ from that limit by O(1e-9) of the gap's scale, so the cut needs no scaling
# with the sampling.
AT_CONTACT = 1e-9


def _off(s, s_c):
    return np.abs(s - s_c) > AT_CONTACT * max(1.0, abs(s_c))


def substrate_gap(s, z, length, theta_end):
    """Clearance of a segment whose end (at s = length) stands on the substrate:
    z/(length - s), which tends to sin(theta_end) at the end."""
    with np.errstate(divide="ignore", invalid="ignore"):
        off = (s < length) & _off(s, length)
        return np.where(off, z / np.where(off, length - s, 1.0), np.sin(theta_end))


def rolled_substrate_gap(s, z, s_c, phi):
    """Clearance of a rod tangent to the substrate at s = s_c (a rolling contact):
    z/(s - s_c)^2, which tends to the curvature's half, phi/2, at the contact."""
    with np.errstate(divide="ignore", invalid="ignore"):
        off = _off(s, s_c)
        return np.where(off, z / np.where(off, (s - s_c) ** 2, 1.0), 0.5 * phi)


# A sample this close to the substrate (in L) is a contact's or a foot's own, on it
# to round-off: the clearance's ratio is singular there, and the rod's dips
# (``with_dips``) are not looked for beside it.
ON_SUBSTRATE = 1e-12
# A dip this close (as a fraction of its interval) to a sample is that sample's.
DIP_EDGE = 1e-4


def with_dips(s, th, x, z):
    """The samples (s, theta, x, z) of a rod, from its load point out, with the
    lowest point of each interval between two of them inserted where it lies
    inside and below both: the minimum of the cubic through the two samples'
    heights and slopes (dz/ds = -sin theta; off by h^4 |z^(4)| / 384). A rod
    that comes down onto the substrate between two samples, 1/120 apart, is
    below them by up to kappa h^2 / 8, and its clearance's samples missed it: a
    135.2 deg hinged arch's middle dipped 2.7e-6 into the substrate, its nearest
    sample 9e-7 above it. Taken at the sample where the dip enters or leaves its
    interval, the lowest point is that sample: the clearance's minimum stays
    continuous along a path. Intervals beside a sample on the substrate (a
    contact's or a foot's) are left alone. (x and theta at a dip: linear; they
    only say where it is.)"""
    s, th, x, z = (np.asarray(a, dtype=float) for a in (s, th, x, z))
    h = np.diff(s)
    z0, z1 = z[:-1], z[1:]
    m0, m1 = -np.sin(th[:-1]) * h, -np.sin(th[1:]) * h
    # p(t) = (2t^3 - 3t^2 + 1) z0 + (t^3 - 2t^2 + t) m0 + (3t^2 - 2t^3) z1 + (t^3 - t^2) m1;
    # p'(t) = a t^2 + b t + c, its root where p'' = 2 a t + b > 0 is the minimum
    a = 6 * (z0 - z1) + 3 * (m0 + m1)
    b = 6 * (z1 - z0) - 4 * m0 - 2 * m1
    c = m0
    disc = b * b - 4 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = 2 * c / (-b - np.sqrt(np.maximum(disc, 0.0)))
    ok = ((disc >= 0) & (h > 0) & np.isfinite(t) & (t >= DIP_EDGE) & (t <= 1 - DIP_EDGE)
          & (np.abs(z0) > ON_SUBSTRATE) & (np.abs(z1) > ON_SUBSTRATE))
    if not ok.any():
        return s, th, x, z
    k, t = np.nonzero(ok)[0], t[ok]
    p = ((2 * t**3 - 3 * t**2 + 1) * z0[k] + (t**3 - 2 * t**2 + t) * m0[k]
         + (3 * t**2 - 2 * t**3) * z1[k] + (t**3 - t**2) * m1[k])
    low = p < np.minimum(z0[k], z1[k])
    if not low.any():
        return s, th, x, z
    k, t, p = k[low], t[low], p[low]

    def between(v):
        return v[k] + t * (v[k + 1] - v[k])

    return (np.insert(s, k + 1, between(s)), np.insert(th, k + 1, between(th)),
            np.insert(x, k + 1, between(x)), np.insert(z, k + 1, p))


def smallest(g, s, x, z):
    """(min of the gap g, where: the arc length s and the point) over samples."""
    k = int(np.argmin(g))
    return float(g[k]), {"s": float(s[k]), "x": float(x[k]), "y": float(z[k])}


def recast(model, cls, **attrs):
    """The same arch under another class (another end geometry): the physics, the
    modes and the shot counters carry over; the cache and the scales do not."""
    new = cls.__new__(cls)
    new.__dict__.update(model.__dict__)
    new.__dict__.update(attrs)
    new._cache = {}
    new._rescale()
    return new


class Segment:
    """The rod between the load point and one end, shot from the end.

    ``free`` is the end's unknown (theta for a moment-free end, kappa for a
    clamped one, or where the end angle is known otherwise: ``theta_end``, phi
    for a clamp, pi at a rolling contact)."""

    def __init__(self, phi, length, support, free=None, theta_end=None):
        self.phi, self.length, self.support = phi, length, support
        self.free = free or ("kappa" if support.kind == "clamped" else "theta")
        self.theta_end = phi if theta_end is None else theta_end

    def end_param0(self) -> float:
        """The end's free parameter on the stress-free arc: theta = phi or kappa = phi."""
        return self.phi

    def shoot(self, q, rtol, method="closed"):
        return ode.shoot(self.phi, q, rtol, length=self.length, free=self.free,
                         theta_end=self.theta_end, method=method)

    def shape(self, q, rtol, n, method="closed"):
        return ode.shape(self.phi, q, rtol=rtol, n=n, length=self.length, free=self.free,
                         theta_end=self.theta_end, method=method)


def along_substrate(phi, length, support) -> Segment:
    """A segment whose end lies along the substrate (theta = pi there) with its
    curvature the unknown: a pressed hinge (kappa_end), a lying rod where it leaves
    the substrate (kappa = 0), a touching tip's loaded segment at its contact."""
    return Segment(phi, length, support, free="kappa", theta_end=np.pi)


def lying_substrate_gap(s, z, s_c, fy):
    """Clearance of a rod that leaves the substrate at s = s_c with theta = pi and
    kappa = 0 (a lying contact): z/(s_c - s)^3, which tends to fy/6 there (the
    curvature grows as fy (s_c - s)); it vanishes where the contact force does."""
    with np.errstate(divide="ignore", invalid="ignore"):
        off = (s < s_c) & _off(s, s_c)
        return np.where(off, z / np.where(off, (s_c - s) ** 3, 1.0), fy / 6.0)


def shot_amplification(seg, q, shot) -> float:
    """How much a shot amplifies a change of the state it starts from, which is how
    much it amplifies its integrator's error: the largest entry of its derivative
    in the end's unknown (dy0[:, 0]) and, where the end's angle is given instead
    (free = "kappa": a clamped end, a cut of multiple shooting, a pressed hinge),
    in that angle too. The shot has no column for it; the elastica's invariance
    under rotation gives it from the force columns (full_arch._end_shot). It can
    be the larger by far: 650 against 81 on a clamped arch's piece at |f| ~ 170,
    where the integrated shot at rtol 1e-8 was 1.7e-6 off in kappa."""
    d = shot.dy0
    amp = float(np.max(np.abs(d[:, 0])))
    if seg.free == "kappa":
        y = shot.y0
        rot = np.array([1.0, 0.0, y[3], -y[2]]) - q[2] * d[:, 1] + q[1] * d[:, 2]
        amp = max(amp, float(np.max(np.abs(rot))))
    return amp


def verifies_in_batch(m) -> bool:
    """Whether m's re-check is the shooting one, which verify_many batches. Other
    re-checks (collocation's defect) depend on the corrector's state at the point
    and must run when the point is made."""
    return type(m).verified_residual is ArchModel.verified_residual


def verify_many(pairs) -> list:
    """``verified_residual`` of each (model, u) pair, with the "verify" shots of all
    of them integrated together (``ode.verify_batch``): the same independent
    DOP853 re-check, each shot to the same rtol, at about one shot's overhead.

    The shots a point needs are found by evaluating it with each shot answered
    from the batch, or recorded as missing (and answered by a placeholder). A
    shot whose input depends on another shot's result (the touching ends' second
    segment) is recorded again, with its true input, in the next round. A point
    whose every shot was served from the batch gets its residual. Models with a
    re-check of their own (collocation's defect) keep it.
    """
    if ode.dop853 is None:         # no lean DOP853 (see ode.py): one at a time, solve_ivp
        return [m.verified_residual(u) for m, u in pairs]
    out = [None] * len(pairs)
    known = {}                     # point -> [(shot key, state at the load point)]
    todo = []
    for i, (m, u) in enumerate(pairs):
        if verifies_in_batch(m):
            known[i] = []
            todo.append(i)
        else:
            out[i] = m.verified_residual(u)
    for _ in range(8):             # rounds: one per level of shot dependency
        pending = []
        for i in todo:
            m, u = pairs[i]
            calls, missing = [0], []

            def replay(seg, q, rtol, i=i, m=m, calls=calls, missing=missing):
                k = calls[0]
                calls[0] += 1
                key = (seg.length, seg.free, seg.theta_end, float(q[0]), float(q[1]),
                       float(q[2]), rtol)
                have = known[i]
                if not missing and k < len(have) and have[k][0] == key:
                    y0 = have[k][1]
                else:
                    # only the first missing shot's input is sure (it follows from u
                    # and served shots); those after it wait for the next round
                    if not missing:
                        pending.append((i, k, key, m))
                    missing.append(k)
                    y0 = ode._end_state(m.phi, [key[3]], seg.free, seg.theta_end)[:4]
                return ode.Shot(y0=np.array(y0), dy0=np.full((4, 3), np.nan), nfev=0,
                                method="verify")

            m._replay = replay
            try:
                with np.errstate(all="ignore"):     # placeholders may give anything
                    res = m._verify_uncached(u)
            except (ArithmeticError, ValueError):
                if not missing:
                    raise
            finally:
                m._replay = None
            if not missing:
                out[i] = res
        todo = [i for i in todo if out[i] is None]
        if not pending:
            break
        groups = {}
        for i, k, key, m in pending:
            groups.setdefault((m.phi, key[6]), []).append((i, k, key, m))
        for (phi, rtol), reqs in groups.items():
            try:
                Y0 = ode.verify_batch(phi, [((key[3], key[4], key[5]), key[0], key[1],
                                             key[2]) for _, _, key, _ in reqs], rtol)
            except FloatingPointError:      # one lane the integrator cannot do: those
                todo = [i for i in todo if i not in {r[0] for r in reqs}]  # go alone
                for i, _, _, m in reqs:
                    out[i] = m.verified_residual(pairs[i][1])
                continue
            for (i, k, key, m), y in zip(reqs, Y0):
                del known[i][k:]
                known[i].append((key, y))
                m.shot_counts["verify"] += 1
    for i in todo:                 # not resolved in the rounds: one at a time
        out[i] = pairs[i][0].verified_residual(pairs[i][1])
    return out


class ArchModel:
    """Base of the half and full arch. Subclasses define ``ends``, the unknowns
    (``undeformed``), ``_evaluate`` and ``_equations``."""

    method = "shooting"

    @property
    def method_used(self) -> str:
        """The method as a run reports it (rows, method_switch events)."""
        return self.method
    ends: tuple = ()
    symmetric = False
    # "closed" (pendulum.py, the integrator where it refuses) or "integrate"
    shots = "closed"

    def __init__(self, phi, supports: dict, control, tol, modes=None, dx_stick=None):
        self.phi, self.supports, self.control, self.tol = phi, dict(supports), control, tol
        self.modes = dict(modes or {e: s.initial_mode() for e, s in self.supports.items()})
        self.dx_stick = dict(dx_stick or {e: 0.0 for e in self.supports})
        self.x0 = np.sin(phi) / phi
        self.h = (1.0 - np.cos(phi)) / phi
        self.rtol = integrator_rtol(tol)
        # Typical sizes, so that one tol means the same for every unknown and
        # shallow arches (phi -> 0) are as well scaled as deep ones: angles
        # ~ min(phi, 1), displacements ~ the height h (dy <= h), forces ~ a
        # tenth of the linear pinned stiffness times h.
        from ..linear import K_pin   # linear theory sits beside, not above, physics
        self.ang, self.a = min(phi, 1.0), self.h
        self.f = 0.1 * float(K_pin(phi)) * self.a
        # Horizontal forces of shallow arches are larger by |C_xy/C_xx| ~ 25/(16 phi)
        # (the pinned arch's thrust), up to the order of its buckling loads.
        from ..linear import fx_over_fy_pinned
        self.fh = max(self.f, min(self.f * abs(float(fx_over_fy_pinned(phi))), FH_CAP))
        self.lam_scale = self.a if control == DISPLACEMENT else 2 * self.f
        self._cache = {}
        # shots by method; with_modes' copies share it, so it counts a whole run
        self.shot_counts = {"closed": 0, "integrate": 0, "verify": 0}
        # shot -> its amplification, where that would lift the re-check's error
        # (amplification x verify_rtol) toward tol; shared by the copies, like
        # shot_counts, since the re-check runs at the end of the run
        self._amplified = {}

    _replay = None       # set by verify_many: serves "verify" shots from a batch
    max_amplification = None     # the half arch's hand-over to collocation (half_arch.py)
    refused = None               # why the last shot refused: it cannot reach tol

    def _shoot(self, seg, q, rtol, method=None):
        if method == "verify":
            rtol = self._verify_rtol_at(seg, q, rtol)
            if self._replay is not None:
                return self._replay(seg, q, rtol)
        shot = seg.shoot(q, rtol, method or self.shots)
        self.shot_counts[shot.method] += 1
        self.refused = None
        if shot.method != "verify":
            self._note_amplification(seg, q, shot)
        # (collocation models shoot only for tangents and rates: not their accuracy)
        if (shot.method == "integrate" and self.max_amplification is None
                and self.method == "shooting"):
            # An integrated shot's error grows with the segment, as an end perturbation
            # does (shot_amplification: ~exp(sqrt(f) length) at large forces). Where
            # that would lift it above tol, shoot again tighter: the corrector's rtol =
            # tol/100 is then not enough (a 170 deg pinned arch at P ~ 130: 1e-8 off).
            # (The half arch under solver.method = "auto" hands such points to
            # collocation instead: max_amplification.)
            amp = shot_amplification(seg, q, shot)
            if amp * rtol > self.tol and rtol > MIN_RTOL:
                # aimed at the error the shot must come within below (0.1 tol): aimed
                # at tol itself, a clamped arch's piece came to 2e-7 at tol 1e-6
                r2 = max(0.1 * self.tol / amp, MIN_RTOL)
                tight = seg.shoot(q, r2, "integrate")
                self.shot_counts["integrate"] += 1
                # the two shots' difference is the first one's error; DOP853's error
                # scales with rtol, which gives the tight one's
                err = float(np.max(np.abs(tight.y0 - shot.y0))) * r2 / rtol
                while err > 0.1 * self.tol and r2 > MIN_RTOL:
                    # a decade tighter, the estimate from the two tight shots: the
                    # scaling is DOP853's design, not exact, and a 164.5 deg clamped
                    # arch's held rod at P = 102 (amplification 1.2e3) was refused
                    # at tol 1e-6 on an estimate of 1.0e-7 against 1e-7
                    r3 = max(0.1 * r2, MIN_RTOL)
                    tighter = seg.shoot(q, r3, "integrate")
                    self.shot_counts["integrate"] += 1
                    err = float(np.max(np.abs(tighter.y0 - tight.y0))) * r3 / r2
                    tight, r2 = tighter, r3
                if err > 0.1 * self.tol:
                    self.refused = (f"the shooting cannot reach tol here: at rtol {r2:.2g} "
                                    f"its error is still ~{err:.1g} (forces |f| = "
                                    f"{float(np.hypot(q[1], q[2])):.3g} amplify it "
                                    f"{amp:.3g}-fold over a segment of length "
                                    f"{seg.length:.3g})")
                    raise FloatingPointError(self.refused)
                shot = tight
        return shot

    AMPLIFIED_KEPT = 20000       # bounds the record; a shot dropped from it keeps the default

    @staticmethod
    def _shot_key(seg, q):
        return (seg.length, seg.free, seg.theta_end, float(q[0]), float(q[1]), float(q[2]))

    def _note_amplification(self, seg, q, shot):
        amp = shot_amplification(seg, q, shot)
        if amp * self.verify_rtol > 1e-2 * self.tol:
            rec = self._amplified
            rec[self._shot_key(seg, q)] = amp
            if len(rec) > self.AMPLIFIED_KEPT:
                rec.pop(next(iter(rec)))

    def _verify_rtol_at(self, seg, q, rtol):
        """The re-check's rtol for this shot: verify_rtol, or tighter where the
        corrector's shot of the same segment at the same q showed that the flow
        amplifies the integration error (large forces), so that the re-check's own
        error stays 100x below tol (below DOP853's relative floor, as an absolute
        tolerance: ``ode.tolerances``). Without it the re-check is the less accurate
        of the two where the corrector's shots were tightened (``_shoot``), and
        reads a point as missing tol that meets it."""
        amp = self._amplified.get(self._shot_key(seg, q))
        return rtol if amp is None else min(rtol, 1e-2 * self.tol / amp)

    def _shoot_rolled(self, end, length, fx, fy, rtol, method=None, lying=False):
        """The loaded segment of a rolling end, from its contact back to the load point.

        The end state is fixed (theta = pi, kappa = phi; lying, kappa = 0) and the
        length varies, so column 0 of dy0 is d/d(length): -f at s = 0, the flow
        being autonomous.
        """
        sup = self.supports[end]
        seg = along_substrate(self.phi, length, sup) if lying else Segment(self.phi, length, sup)
        shot = self._shoot(seg, [0.0 if lying else np.pi, fx, fy], rtol, method)
        d0 = shot.dy0.copy()
        d0[:, 0] = -ode.rhs(0.0, shot.y0, fx, fy)
        return dataclasses.replace(shot, dy0=d0)

    # -- modes ------------------------------------------------------------------
    def with_modes(self, modes=None, dx_stick=None):
        new = copy.copy(self)
        new.modes = {**self.modes, **(modes or {})}
        new.dx_stick = {**self.dx_stick, **(dx_stick or {})}
        new._cache = {}
        new._rescale()
        return new

    def horizontal_scale(self, end):
        mode = self.modes[end]
        if mode == "stuck" or (self.slide is not None and end == self.slide[0]):
            return self.a
        if mode == "spring":
            return self.fh + self.supports[end].k * self.a
        return self.fh

    # -- evaluation ------------------------------------------------------------------
    def evaluate(self, u, rtol=None, method=None):
        """Observables and their gradients in u at the point u (cached)."""
        rtol = self.rtol if rtol is None else rtol
        key = (tuple(np.asarray(u, dtype=float)), rtol, method)
        hit = self._cache.get(key)
        if hit is None:
            obs, g = self._evaluate(np.asarray(u, dtype=float), rtol, method)
            hit = ({k: float(v) for k, v in obs.items()}, g)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def residual_jacobian(self, u, rtol=None, method=None):
        obs, g = self.evaluate(u, rtol, method)
        rows = self._equations(obs, g)
        return np.array([r[0] for r in rows]), np.vstack([r[1] for r in rows])

    # -- a slide at fixed dy ------------------------------------------------------
    # (end, dy): the end's dx is driven (the continuation's unknown lam) and dy is
    # held. Its states are the arch held by the end at each dx: the path of an end
    # that slides, slowly, at fixed indentation (snap_search._slide).
    slide = None

    def with_slide(self, end, dy):
        """The same arch with ``end`` driven in dx at fixed dy (displacement control,
        shooting models). The end's mode is then a label only: the caller sets it to
        the way the end slides."""
        new = self.with_modes()
        new.slide = (end, float(dy))
        new._rescale()
        return new

    def end_condition(self, end, obs, g):
        if self.slide is not None and end == self.slide[0]:
            return obs[f"dx_{end}"] - obs["lam"], g[f"dx_{end}"] - g["lam"]
        sup = self.supports[end]
        o = {"fx": obs[f"fx_{end}"], "fy": obs[f"fy_{end}"], "dx": obs[f"dx_{end}"]}
        gg = {"fx": g[f"fx_{end}"], "fy": g[f"fy_{end}"], "dx": g[f"dx_{end}"]}
        return sup.condition(self.modes[end], o, gg, self.dx_stick[end])

    def control_equation(self, obs, g):
        if self.slide is not None:
            return obs["dy"] - self.slide[1], g["dy"]
        c = "dy" if self.control == DISPLACEMENT else "P"
        return obs[c] - obs["lam"], g[c] - g["lam"]

    @property
    def verify_rtol(self) -> float:
        return max(self.rtol * 1e-2, MIN_RTOL)

    def verified_residual(self, u) -> float:
        """Residual re-evaluated by an independent method: DOP853 integration,
        100x tighter than the corrector's, whichever method the corrector shot with.
        (``verify_many`` does the same for many points in one batch.)"""
        G, _ = self.residual_jacobian(u, rtol=self.verify_rtol, method="verify")
        return float(np.max(np.abs(G / self.residual_scale)))

    def _verify_uncached(self, u) -> float:
        """verified_residual past the cache (verify_many's placeholders must not stick)."""
        obs, g = self._evaluate(np.asarray(u, dtype=float), self.verify_rtol, "verify")
        G = np.array([r[0] for r in self._equations(obs, g)])
        return float(np.max(np.abs(G / self.residual_scale)))

    def observe(self, u) -> dict:
        return dict(self.evaluate(u)[0])

    def gradient(self, u, name: str) -> np.ndarray:
        return self.evaluate(u)[1][name]

    def lam_index(self) -> int:
        return len(self.scale) - 1

    # -- contact ----------------------------------------------------------------------
    def contact_gaps(self, u, n: int = 121) -> dict:
        """Signed gaps ``self`` and ``substrate``, each > 0 while the arch is clear
        of that contact (each geometry's ``_gaps`` says how it is measured)."""
        return {k: v for k, (v, _) in self._gaps_cached(u, n).items()}

    def contact_where(self, u, kind: str, n: int = 121) -> dict:
        """Where the gap of ``kind`` is smallest: the arc length s from the centre
        (positive toward the right end; on the half arch its mirror image -s
        touches too) or the two that meet, and the point."""
        return self._gaps_cached(u, n)[kind][1]

    def _gaps_cached(self, u, n):
        # both gaps come from one shape, and each contact event asks at the same point
        key = ("gaps", tuple(np.asarray(u, dtype=float)), n)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._gaps(u, n)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit
