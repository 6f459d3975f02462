"""Pseudo-arclength continuation: a generic engine that knows nothing of arches.

A *problem* supplies, for unknowns ``u`` in R^n (the last one or any named
one being the control):

* ``scale`` (n,) and ``residual_scale`` (n-1,): typical sizes, so that the
  engine works in O(1) variables and the tolerance means the same thing for
  every component;
* ``residual_jacobian(u) -> (G, J)``: G in R^(n-1), J = dG/du of shape (n-1, n);
* optionally ``correct(u_pred, tangent, step) -> (u, info)``, a corrector of its
  own (collocation uses scipy's solve_bvp); Newton is used otherwise.

The engine provides the tangent predictor, the Newton corrector on the
arclength-bordered system, adaptive steps with guards against branch jumping
(the angle between successive tangents; the sign of the bordered determinant
det [J; t], which a jump to a nearby branch flips; a rate event's quantity and
its trend, which show a step past a root of the rate), fold detection (sign
change of the control component of the tangent) and user events, all localised
to ``tol`` in arclength. It is stepped by the caller (``step()``), who decides
what an event means.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

# Settings with their reasons; every one is overridable per engine.
MAX_NEWTON = 8          # quadratic convergence needs ~3; more means a bad predictor
MAX_ANGLE = 0.15        # rad between successive tangents: beyond, the step may jump branches
GROW, SHRINK = 1.5, 0.5  # step-size factors after an easy step / a failure
EASY_ITERS = 3          # a step that converged within this many iterations may grow
CRAWL_STEPS = 25        # this many steps in a row, each of which had to shrink ...
CRAWL_FRACTION = 1e-4   # ... or was shorter than this fraction of ds_max, is a stall
# A step over which det [J; t] changes sign either crossed a branch point or
# jumped across the neck between two nearby branches (a branch point of a nearby
# problem: two components of one level set close to its saddle). Only the jump
# goes away as the step shrinks, so such a step is halved down to this fraction
# of ds_max; a sign change that is still there is the caller's (a branch point).
NECK_FLOOR = 2.0 ** -6
# smallest / largest singular value of the scaled J below which a point is singular
# (``singular_to``), or 100 tol (a branch point: 1.6e-7 at tol 1e-8; a jump, 1e-3)
SINGULAR = 1e-5


class ContinuationError(RuntimeError):
    """The engine cannot make progress: step size below ds_min. ``problem`` and
    ``u``: the problem and the last point it stood on, where known (the caller
    may say what the state there is)."""

    def __init__(self, message, problem=None, u=None):
        super().__init__(message)
        self.problem, self.u = problem, u


@dataclass
class Event:
    """A scalar function of (u, tangent) whose sign change stops a step.

    ``direction``: +1 triggers only on - to +, -1 only on + to -, 0 on both.
    ``bisect``: locate by bisection, for a function whose sign is exact but whose
    magnitude jumps at the root (regula falsi would crawl there).
    ``of``: for a rate event, the quantity q(u) whose rate along the path ``fn``
    is (in sign). The sign test misses a step that holds two roots of ``fn`` (q
    turns and turns back); q itself shows it, moving over the step against the
    sign ``fn`` has at both of its ends. Such a step is shortened. ``noise``: a
    change of q this small is no motion. ``floor`` (a directional event only): a
    value within floor of zero has no sign of its own, as a rate at round-off: it
    neither fires the event nor, at a step's base, counts as past it (a slide
    that comes to rest as P grows without bound has a rate of 1e-14 whose sign is
    the solve's).
    ``scale_free``: a function of no scale of its own (a determinant, a unit
    tangent's component). Its margin at a start (``Continuation``) is 100 tol of
    arclength, not of its value: it has a root there when its sign 100 tol behind
    the start differs from its sign 100 tol ahead, and it then starts with the
    sign ahead. ``of_tangent``: fn reads the tangent only (the fold's), so its
    signs there are taken with the tangent there, at a Jacobian each; and only
    where it is within 100 tol of zero (beyond, a root so close ahead is a fold
    to see, not one the start was located on).
    """

    name: str
    fn: Callable[[np.ndarray, np.ndarray], float]
    direction: int = 0
    bisect: bool = False
    of: Callable[[np.ndarray], float] | None = None
    noise: float = 0.0
    floor: float = 0.0
    scale_free: bool = False
    of_tangent: bool = False


@dataclass
class Point:
    u: np.ndarray
    tangent: np.ndarray          # unit tangent in scaled variables
    newton_iters: int
    residual: float              # max |G_i| / residual_scale_i after correction
    info: dict = field(default_factory=dict)


class Bracket(NamedTuple):
    """Where a located event's root lies when the engine could not close its
    bracket to tol: between the corrected points ``a`` and ``b`` (b is the point
    reported), ``width`` apart in the step's scaled arclength (along its base's
    tangent). ``secant``: the root's fraction of the way from a to b on the
    secant of the event's function between them, where that changes sign
    between them (None where not: a base whose value was set, not evaluated);
    its error is second order in the width."""
    a: Point
    b: Point
    width: float
    secant: float | None


@dataclass
class StepResult:
    point: Point
    event: str | None = None     # name of the located event, None for a plain step
    arclength: float = 0.0       # scaled arclength of this step
    also: tuple = ()             # other events whose roots coincide with it; they fire next
    within: Bracket | None = None  # the root's bracket, where it is wider than tol


def _fixed_rows(problem, u, t):
    """The rows R (scaled) a problem asks its states to keep at R w = 0 here (a
    symmetric branch's mirror symmetry, ``symmetry_rows``), or None. A problem
    with them has ``symmetrized(w)`` too, which puts a scaled vector on R w = 0
    exactly."""
    rows = getattr(problem, "symmetry_rows", None)
    return None if rows is None else rows(u, t)


def _solve(A, b, rows):
    """A x = b; with fixed rows appended (``_fixed_rows``) the system is
    overdetermined and consistent: least squares."""
    if rows is None:
        return np.linalg.solve(A, b)
    return np.linalg.lstsq(A, b, rcond=None)[0]


def tangent(problem, u, t_prev):
    """Unit null vector of the scaled Jacobian at u, oriented along t_prev (scaled);
    within the problem's fixed rows where it has them (``_fixed_rows``)."""
    s = np.asarray(problem.scale, dtype=float)
    _, J = problem.residual_jacobian(u)
    R = _fixed_rows(problem, u, t_prev)
    A = np.vstack([J * s / np.asarray(problem.residual_scale)[:, None]]
                  + ([R] if R is not None else []) + [t_prev])
    b = np.zeros(len(A))
    b[-1] = 1.0
    t = _solve(A, b, R)
    if R is not None:
        t = problem.symmetrized(t)
    t /= np.linalg.norm(t)
    return t if t @ t_prev >= 0 else -t


def bordered_det(problem, u, t):
    """det [J; t] in scaled variables (t: unit tangent, scaled). Its sign is
    constant along a branch, through folds too, and flips at a branch point."""
    _, J = problem.residual_jacobian(u)
    A = np.vstack([J * np.asarray(problem.scale, dtype=float)
                   / np.asarray(problem.residual_scale, dtype=float)[:, None], t])
    return float(np.linalg.det(A))


def neck_dets(problem, u, t):
    """Determinants whose signs are each constant along a branch (``_left_branch``):
    det [J; t], and that of each part the problem names (``problem.neck_parts``:
    (problem, state, tangent) triples). A product of two that flip together
    keeps its sign: a symmetric full arch's det [J; t] is its symmetric block's
    times its antisymmetric one's, and a step that jumped across a neck onto a
    branch past a sway flips both."""
    parts = getattr(problem, "neck_parts", None)
    return (bordered_det(problem, u, t),) + tuple(
        bordered_det(*part) for part in (parts(u, t) if parts else ()))


def newton(problem, u_pred, t, tol):
    """Newton on [G(u); t.(u - u_pred)/scale] = 0 (t: unit tangent, scaled).

    Returns (u, iterations, {}) or None when it diverges or does not converge
    within MAX_NEWTON iterations to a step below tol/10 after which the residual
    is below tol/10 too (so that the independent re-check, with its own error
    ~tol/100, finds the point within tol). Where it would fail so, but its steps
    had stopped shrinking at most tol, and its residual too, below tol/10 (their
    round-off floor), it returns that point instead.

    The residual is checked at the point returned, not only the step: where the
    Jacobian is ill-conditioned (a deep arch at P ~ 200 amplifies its end
    parameter 1e6-fold) a step below tol/10 can leave a residual of 3e-6 against
    tol 1e-6, when the Jacobian is a little off. The check costs no shot: the
    tangent at the point asks for the same evaluation next (problems cache it).
    """
    s = np.asarray(problem.scale, dtype=float)
    rs = np.asarray(problem.residual_scale, dtype=float)
    w = u_pred / s
    w_pred = w.copy()
    prev = res_prev = np.inf
    # the first point where the steps stopped shrinking, within tol, and so did the
    # residual, below tol/10: their round-off floor, returned only where Newton
    # would fail. (Near a singular point the steps halve, or turn up, while the
    # residual still falls fast: that is no floor.)
    floor = None
    # a problem's fixed rows (a symmetric branch's symmetry): held as equations too
    R = _fixed_rows(problem, u_pred, t)
    for it in range(1, MAX_NEWTON + 2):
        try:
            G, J = problem.residual_jacobian(w * s)
        except (FloatingPointError, ValueError):
            return floor
        res = np.max(np.abs(G / rs))
        if prev <= 0.1 * tol and res <= 0.1 * tol:
            return w * s, it - 1, {}
        if it > MAX_NEWTON:
            return floor
        F = np.append(G / rs, t @ (w - w_pred))
        A = np.vstack([J * s / rs[:, None], t])
        if R is not None:
            F, A = np.append(F, R @ w), np.vstack([A, R])
        try:
            dw = _solve(A, -F, R)
        except np.linalg.LinAlgError:
            return floor
        step = np.max(np.abs(dw))
        if (floor is None and res <= 0.1 * tol and prev <= tol and step >= prev
                and res >= 0.5 * res_prev):
            # the steps no longer shrink: the solve's round-off floor (the residual's
            # own, amplified), above tol/10 but not above tol, so u is known to tol
            # (a 127.6 deg hinged arch at P = 690, its residual 2e-11 on closed-form
            # shots, steps of 1e-9 at tol 1e-9, never below tol/10)
            floor = (w * s, it - 1, {})
        w = w + dw
        if R is not None:
            w = problem.symmetrized(w)
        if not np.all(np.isfinite(w)) or step > 2 * prev + 1e-14:
            return floor   # diverging: let the step size shrink
        prev, res_prev = step, res
    return floor


def _scaled_singular_values(problem, u):
    """The singular values of the scaled Jacobian at u, largest first."""
    _, J = problem.residual_jacobian(u)
    return np.linalg.svd(J * np.asarray(problem.scale, dtype=float)
                         / np.asarray(problem.residual_scale, dtype=float)[:, None],
                         compute_uv=False)


def singular_to(problem, u, tol, floor=SINGULAR):
    """Whether the scaled Jacobian at u is singular to what is known of it: its
    smallest singular value at most max(floor, 100 tol) times its largest (u is
    located to tol, so a smaller one is no evidence of a regular point)."""
    sv = _scaled_singular_values(problem, u)
    return bool(sv[-1] <= max(floor, 100 * tol) * sv[0])


def kernel_is_two(problem, u, tol):
    """Whether the scaled Jacobian at u has a two-dimensional kernel to what is
    known of it (a branch point): its smallest singular value at most
    max(SINGULAR, 100 tol) times the next, the floor ``singular_to``'s. The
    ill-conditioning of large forces, which shrinks the small values together,
    does not pass this as it passes ``singular_to``'s ratio to the largest: at
    a limit point at P = 132 the two smallest were 9e-5 and 7e-3 of the
    largest (1e-2 apart); at a branch point met by its fold, 2e-8 and 1e-2 at
    every tol from 1e-6 to 1e-9 (2e-6 apart: the point is that sharp, not
    sharper, whatever the tol; at 1e-9 with other BLAS kernels the fold was
    located first)."""
    sv = _scaled_singular_values(problem, u)
    return bool(len(sv) > 1 and sv[-1] <= max(SINGULAR, 100 * tol) * sv[-2])


def corrected(problem, u_pred, t, tol):
    """One correction from u_pred on the hyperplane t.(u - u_pred)/scale = 0, by
    the problem's own corrector where it has one (collocation: solve_bvp, its
    mesh managed), Newton otherwise. Returns (u, iterations, info) or None."""
    if hasattr(problem, "correct"):
        out = problem.correct(u_pred, t, tol)
        return None if out is None else (out[0], out[1].get("iters", 1), out[1])
    return newton(problem, u_pred, t, tol)


def _at_control(guess, lam):
    """guess with its control set to lam, and the control's own axis: the
    arclength row along it pins the control."""
    e = np.zeros(len(guess))
    e[-1] = 1.0
    pred = np.array(guess, dtype=float)
    pred[-1] = lam
    return pred, e


def newton_at_control(problem, guess, lam, tol):
    """``newton`` with the control held at lam, from guess (its other unknowns).
    Returns as newton."""
    return newton(problem, *_at_control(guess, lam), tol)


def correct_at_control(problem, guess, lam, tol):
    """A point at control lam from guess by the problem's own corrector
    (``corrected``). Returns (u, iterations, info), or None where it fails or
    the problem refuses the point (an evaluation error)."""
    try:
        return corrected(problem, *_at_control(guess, lam), tol)
    except (FloatingPointError, ValueError, np.linalg.LinAlgError):
        return None


class Continuation:
    """Follow the solution curve G(u) = 0 from ``u0``.

    ``direction`` orients the first tangent: its dot product with the tangent
    is made positive (in scaled variables). ``guard_necks`` (default on): halve
    a step, down to NECK_FLOOR ds_max, over which det [J; t] changes sign or a
    rate event heading for its root ends further from zero (``_left_branch``);
    off, for a test that shows the jump those guards stop.
    """

    def __init__(self, problem, u0, direction, *, tol: float, ds: float, ds_min: float,
                 ds_max: float, events=(), control_index: int = -1, max_angle: float = MAX_ANGLE,
                 detect_folds: bool = True, disarm_at_start: bool = True,
                 guard_necks: bool = True, armed: tuple = (), crossed_at_start: tuple = ()):
        self.p = problem
        self.s = np.asarray(problem.scale, dtype=float)
        self.rs = np.asarray(problem.residual_scale, dtype=float)
        self.tol = tol
        self.ds, self.ds_min, self.ds_max = ds, ds_min, ds_max
        self.max_angle = max_angle
        self.neck_floor = NECK_FLOOR * ds_max if guard_necks else np.inf
        self.ci = control_index
        self.events = list(events)
        if detect_folds:
            # the control itself shows a step over two folds (it turns and turns back)
            # (scale-free: a unit tangent's component. Its raw margin disarmed a
            # sway's start a step off its branch point, where dy's rate was -6.5e-6
            # with its fold 1.9e-6 on in dy, unseen at tol 1e-6: a 140.9 deg arch)
            self.events.append(Event("fold", lambda u, t: t[self.ci], 0,
                                     of=lambda u: u[self.ci], noise=10 * tol * self.s[self.ci],
                                     scale_free=True, of_tangent=True))
        self.n_corrections = 0
        self._short = 0
        self._last_rates = None      # the rate events' values at the last base, and its step
        u0 = np.asarray(u0, dtype=float)
        t0 = self.tangent(u0, np.asarray(direction, dtype=float) / self.s)
        self.point = Point(u0, t0, 0, self._res(u0))
        self._g = [self._eval(e, self.point) for e in self.events]
        if disarm_at_start:
            # An event that is zero at the start (the point we restart from was
            # located on it) must not fire on noise. A directional event is taken
            # to start on its untriggered side (the caller restarts in a state
            # that admits it), so a crossing in the very first step still counts;
            # a two-way event is armed by the sign it takes next. The events
            # named in ``armed`` keep their sign: the caller knows the start was
            # not located on them, and their root may lie within the first step.
            # A scale-free event's margin is in arclength (``_start_value``).
            start = {-1: 1e-300, 1: -1e-300, 0: 0.0}

            def at_start(e, g):
                if e.name in armed:
                    return g
                v = (self._start_value(e, g) if e.scale_free
                     and not (e.of_tangent and abs(g) >= 100 * tol) else None)
                if v is not None:
                    return v
                return start[e.direction] if abs(g) < 100 * tol else g

            self._g = [at_start(e, g) for e, g in zip(self.events, self._g)]
        # The events named in ``crossed_at_start`` that start on their triggered side
        # (the caller's state is past them already: a unilateral gap negative at
        # a restart is an overlap) start just short of it instead, so that they fire
        # in the first step, located at the start.
        self._g = [-e.direction * 1e-300 if (e.name in crossed_at_start and e.direction
                                             and np.sign(g) == e.direction) else g
                   for e, g in zip(self.events, self._g)]

    def _start_value(self, ev, g):
        """A scale-free event's value at the start: g where it has no root within
        100 tol of arclength (its signs 100 tol behind and ahead along the tangent,
        uncorrected, agree with g's), else the sign it takes ahead, past the root
        the start was located on; None where the problem refuses those off-curve
        states (the margin in raw units then). In raw units (``abs(g) < 100 tol``) a
        determinant can be that small all along: a 177.6 deg arch on soft springs
        has 2e-5 at rest, so a leg's restart short of its sway disarmed it, and it
        armed again past the sway, which went unseen."""
        p = self.point
        h = 100 * self.tol * p.tangent * self.s
        try:
            probes = [p.u + k * h for k in (-1.0, 1.0)]
            behind, ahead = (float(ev.fn(v, self.tangent(v, p.tangent) if ev.of_tangent
                                         else p.tangent)) for v in probes)
        except (FloatingPointError, ValueError, np.linalg.LinAlgError):
            return None
        if np.sign(behind) == np.sign(g) == np.sign(ahead) != 0:
            return g
        return np.sign(ahead) * 1e-300

    # -- the three verbs -------------------------------------------------
    def tangent(self, u, t_prev):
        return tangent(self.p, u, t_prev)

    def correct(self, u_pred, t):
        """One correction, by the problem's own corrector if it has one."""
        self.n_corrections += 1
        return corrected(self.p, u_pred, t, self.tol)

    def retreat(self, point: Point, ds: float):
        """Go back to an earlier accepted point and step again from it with ds: for
        a caller that finds the last step jumped (an event the step cannot have
        crossed, such as a branch point where the Jacobian is regular)."""
        self.point = point
        self.ds = max(min(ds, self.ds_max), self.ds_min)
        self._g = [self._eval(e, point) for e in self.events]
        self._last_rates = None

    # -- stepping ----------------------------------------------------------
    def _res(self, u):
        G, _ = self.p.residual_jacobian(u)
        return float(np.max(np.abs(G / self.rs)))

    def _point_at(self, base: Point, sigma: float):
        out = self.correct(base.u + sigma * base.tangent * self.s, base.tangent)
        if out is None:
            return None
        u, iters, info = out
        try:
            # the corrector's last update is evaluated here for the first time: a
            # problem that refuses it (it cannot vouch for its accuracy) fails the
            # step as a corrector that diverges does
            t = self.tangent(u, base.tangent)
            return Point(u, t, iters, self._res(u), info)
        except (FloatingPointError, ValueError):
            return None

    @staticmethod
    def _eval(ev: Event, pt: Point) -> float:
        return float(ev.fn(pt.u, pt.tangent))

    def _triggered(self, ev, g0, g1):
        if ev.floor and ev.direction:
            # within the floor: no sign; a base there is on the untriggered side
            if abs(g1) <= ev.floor or np.sign(g1) != ev.direction:
                return False
            return abs(g0) <= ev.floor or np.sign(g0) == -ev.direction
        if g0 == 0.0:
            return False
        if np.sign(g0) == np.sign(g1) and g1 != 0.0:
            return False
        return ev.direction == 0 or np.sign(g1 - g0) == ev.direction

    def _left_branch(self, new, at_base, det_base, slopes):
        """Whether the step to ``new`` may have left its branch unseen by the angle
        guard, so that it should be halved (each guard down to its own floor):

        * a rate event's quantity moved over the step against the rate's sign at
          both ends: the rate changed sign twice inside the step (ds_min);
        * det [J; t] changed sign: a jump across the neck to a nearby branch, or a
          branch point, which stays as the step shrinks (NECK_FLOOR);
        * a rate heading for its root within the step (its trend over the last
          step says so) ends it further from zero on the same side: the step went
          past the root onto a nearby piece where the rate is back (NECK_FLOOR).
        """
        rate_events = [e for e in self.events if e.of is not None]
        g_new = [self._eval(ev, new) for ev in rate_events]
        if self.ds > self.ds_min * 1.01:
            for ev, (g0, q0), g1 in zip(rate_events, at_base, g_new):
                dq = float(ev.of(new.u)) - q0
                if np.sign(g0) == np.sign(g1) != 0 and np.sign(dq) == -np.sign(g1) \
                        and abs(dq) > ev.noise:
                    return True
        if self.ds <= self.neck_floor:
            return False
        if any(d and np.sign(g) == -d
               for d, g in zip(det_base, neck_dets(self.p, new.u, new.tangent))):
            return True
        for (g0, _), g1, slope in zip(at_base, g_new, slopes or ()):
            if g0 != 0.0 and np.sign(g0 + slope * self.ds) == -np.sign(g0) \
                    and np.sign(g1) == np.sign(g0) and abs(g1) > abs(g0):
                return True
        return False

    def step(self) -> StepResult:
        """Take one accepted step; stop at the first event inside it, located to tol."""
        base = self.point
        shrunk = False
        at_base = [(self._eval(e, base), float(e.of(base.u))) for e in self.events
                   if e.of is not None]
        rates = [g for g, _ in at_base]
        slopes = None
        if self._last_rates is not None and len(self._last_rates[0]) == len(rates):
            before, ds_before = self._last_rates
            slopes = [(g - gb) / ds_before for g, gb in zip(rates, before)]
        # a base on a branch point (located there: det ~ 0) has no side to keep
        det_base = neck_dets(self.p, base.u, base.tangent) if self.neck_floor < np.inf \
            else ()
        det_base = [np.sign(g) if abs(g) > 100 * self.tol else 0.0 for g in det_base]
        while True:
            if self.ds < self.ds_min:
                raise ContinuationError(
                    f"step size {self.ds:.3g} below ds_min={self.ds_min:.3g}: the corrector "
                    f"does not converge (residual {base.residual:.3g}) near u={base.u}",
                    self.p, base.u)
            new = self._point_at(base, self.ds)
            if new is None:
                self.ds *= SHRINK
                shrunk = True
                continue
            angle = np.arccos(np.clip(new.tangent @ base.tangent, -1.0, 1.0))
            if angle > self.max_angle and self.ds > self.ds_min * 1.01:
                self.ds = max(self.ds * SHRINK, self.ds_min)
                continue
            if self._left_branch(new, at_base, det_base, slopes):
                self.ds = max(self.ds * SHRINK, self.ds_min)
                continue
            break
        used = self.ds
        # A corrector that converges only after shrinking, step after step
        # (ill-conditioning), makes the path crawl: say so instead of crawling.
        self._short = self._short + 1 if (shrunk or used < CRAWL_FRACTION * self.ds_max) else 0
        if self._short >= CRAWL_STEPS:
            raise ContinuationError(
                f"{CRAWL_STEPS} steps in a row had to shrink or stayed below "
                f"{CRAWL_FRACTION:g} ds_max: the corrector is failing (ill-conditioned?) "
                f"near u={new.u}", self.p, new.u)
        if new.newton_iters <= EASY_ITERS and angle < 0.5 * self.max_angle:
            self.ds = min(self.ds * GROW, self.ds_max)
        g1 = [self._eval(e, new) for e in self.events]
        hits = [i for i, e in enumerate(self.events) if self._triggered(e, self._g[i], g1[i])]
        if not hits:
            # A disarmed event (zero at the start) arms once clearly off zero.
            self._g = [g if (g0 != 0.0 or abs(g) >= 100 * self.tol) else 0.0
                       for g0, g in zip(self._g, g1)]
            self.point = new
            self._last_rates = (rates, used)
            return StepResult(new, None, used)
        # Locate each hit; the earliest one along the arc wins.
        best = None
        for i in hits:
            sig, pt, within = self._locate(self.events[i], base, used, self._g[i], g1[i], new)
            if best is None or sig < best[0]:
                best = (sig, pt, i, within)
        sig, pt, i, within = best
        g_at = [self._eval(e, pt) for e in self.events]
        # An event already past its root at the located point has its root there
        # too, within the location's tol (the earliest root wins): at a pitchfork's
        # vertex the control's rate, the force's rate and det [J; t] vanish
        # together. It keeps its value from before the step, so that it fires in
        # the next step, from this point: taken at the point, its sign change would
        # be lost. The caller hears of it (``also``).
        also = []
        for j in hits:
            if j != i and self._triggered(self.events[j], self._g[j], g_at[j]):
                g_at[j] = self._g[j]
                also.append(self.events[j].name)
        # The located event is set to the sign it takes past the point, so it
        # does not fire again; others keep their value at the located point.
        g_at[i] = np.sign(g1[i]) * 1e-300 if g1[i] != 0 else 0.0
        self._g = g_at
        self.point = pt
        self._last_rates = None      # a rate just changed sign here: no trend across it
        return StepResult(pt, self.events[i].name, sig, tuple(also), within)

    def _locate(self, ev, base, ds, g0, g1, new):
        """Illinois regula falsi (or bisection) on the arclength sigma in (0, ds), to tol.

        Returns (sigma, point, within): the point at the bracket's far end, and
        None where the bracket closed to tol, else the Bracket (the corrector
        failed inside it: the root is known only that well).
        """
        a, b, ga, gb = 0.0, ds, g0, g1
        if ev.floor and np.sign(ga) == np.sign(gb):
            # a base within the floor, past the root already: the root lies at the
            # base, to the floor; its value there is a sign (bisect to it)
            ga = -np.sign(gb) * 1e-300
        pa, pb, side = base, new, 0
        for _ in range(60):
            if b - a <= self.tol:
                break
            # a disarmed start's value (+-1e-300) is a sign, not a value: a secant
            # through it points at the start itself, and round-off there can have
            # the far end's sign (a 158.1 deg spring arch's rolled tail, its margin
            # 0 at the roll and +7e-6 halfway, "unrolled" 3.5e-18 past its start at
            # tol 1e-6): bisect until the bracket has a value at both ends
            unknown = min(abs(ga), abs(gb)) <= 1e-300
            m = (b - gb * (b - a) / (gb - ga) if gb != ga and not ev.bisect and not unknown
                 else 0.5 * (a + b))
            if not (a < m < b):
                m = 0.5 * (a + b)
            pm = self._point_at(base, m)
            if pm is None:
                # The corrector can fail near the root itself: at a branch point
                # the bordered Jacobian is singular, and near one Newton cannot
                # reach a tight tol. Bisect, then try the quarter points, so that
                # the bracket closes on the failure's width instead of stopping
                # at the step's end.
                for m in (0.5 * (a + b), a + 0.25 * (b - a), a + 0.75 * (b - a)):
                    pm = self._point_at(base, m)
                    if pm is not None:
                        break
                else:
                    break
            gm = self._eval(ev, pm)
            if gm == 0.0:
                return m, pm, None
            if np.sign(gm) == np.sign(gb):
                b, gb, pb = m, gm, pm
                if side == -1:
                    ga *= 0.5
                side = -1
            else:
                a, ga, pa = m, gm, pm
                if side == 1:
                    gb *= 0.5
                side = 1
        if b - a <= self.tol:
            return b, pb, None
        # the bracket's own values were halved (Illinois) or set (a disarmed start):
        # the secant takes the function at its two corrected ends
        g_a, g_b = self._eval(ev, pa), self._eval(ev, pb)
        secant = g_a / (g_a - g_b) if g_a * g_b < 0 else None
        return b, pb, Bracket(pa, pb, b - a, secant)
