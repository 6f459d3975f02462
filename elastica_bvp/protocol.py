"""Loading protocols: waypoints of the control, friction switching and the snap rule.

The driver walks a list of control waypoints (dy under displacement control,
P under force control). Between waypoints it continues the current branch by
pseudo-arclength; an event ends a stretch and is acted on here:

* ``stick_to_slip``: a stuck end reached ``|f_x| = mu f_y``; its condition is
  switched to slip in the direction ``f_x`` pushes it, and the run restarts
  from the located point (a COCO-style ``stick2slip`` restart).
* ``slip_to_stick``: a slipping end's velocity reversed, or the loading did
  (a turning waypoint); the end sticks where it is.
* ``snap``: the admissible path turns back in the control. That is a fold of
  the current branch, or a slip that can only start backwards ("unstable
  slip"). The arch jumps at fixed control to the next admissible equilibrium on
  the continued branch at the same control, and loading continues from there.
  The unstable stretch followed to find the landing is kept apart
  (``Result.unstable``): it is never reported as an equilibrium path.
* ``lift_off``: ``f_y`` returned to 0 at a unilateral end; the run ends.
"""
from __future__ import annotations

import time

import numpy as np

from .elastica.half_arch import DISPLACEMENT, HalfArch
from .elastica.supports import slip_sign, state_name
from .numerics.continuation import Continuation, ContinuationError, Event, tangent

# Step sizes in scaled arclength (unknowns divided by their phi-scaling).
DS_START, DS_MAX = 0.02, 0.08
DS_MIN = 1e-10
MAX_STEPS = 20000       # per run: beyond, the path is not going anywhere
MAX_SNAP_LENGTH = 50.0  # scaled arclength allowed to find a snap's landing

# status codes, scipy style
TERMINATION_MESSAGES = {
    0: "The loading path was followed to its last waypoint.",
    1: "The run ended at lift-off: the contact force returned to zero.",
    2: "The run stopped at a contact (self or substrate) that the half-arch model does "
       "not follow; the path up to it is exact.",
    -1: "The continuation stalled: the step size fell below ds_min.",
    -2: "A snap found no landing on the continued branch.",
    -3: "The maximum number of steps was reached.",
}


class Driver:
    """Follow a half-arch model along waypoints; collects points and events."""

    def __init__(self, model: HalfArch, waypoints, tol: float, progress=None,
                 fallback: bool = False, contacts=("substrate",)):
        self.m = model
        self.contacts = tuple(contacts)
        self.fallback = fallback
        self.sup = model.support
        self.tol = tol
        self.wp = [float(w) for w in waypoints]
        self.progress = progress
        self.points, self.events, self.unstable = [], [], []
        self.steps = 0
        self.status, self.message = None, None

    # -- recording -----------------------------------------------------------
    def _record(self, prob, u, branch="stable", info=None):
        obs = prob.observe(u)
        row = {"dy": obs["dy"], "P": obs["P"], "fx": obs["fx"], "fy": obs["fy"],
               "dx": obs["dx"], "theta_L": obs["theta_L"],
               "state": state_name(prob.mode, self.sup.kind) if self.sup.kind != "pinned"
               else "pinned",
               "residual": prob.verified_residual(u), "method": prob.method,
               "_u": np.array(u, dtype=float)}
        if info:
            row.update(info)
        (self.points if branch == "stable" else self.unstable[-1]).append(row)
        return row

    def _event(self, kind, prob, u, **extra):
        obs = prob.observe(u)
        ev = {"kind": kind, "dy": obs["dy"], "P": obs["P"], "fx": obs["fx"], "fy": obs["fy"],
              "dx": obs["dx"]}
        ev.update(extra)
        self.events.append(ev)
        return ev

    # -- events of a mode ------------------------------------------------------
    def _events(self, prob, d, target):
        ci = 3
        ev = [Event("waypoint", lambda u, t: d * (target - u[ci]), -1)]
        if self.sup.has_friction and prob.mode == "stuck":
            mu = self.sup.mu
            ev.append(Event("slip_out", lambda u, t: mu * u[2] + u[1], -1))
            ev.append(Event("slip_in", lambda u, t: mu * u[2] - u[1], -1))
        sgn = slip_sign(prob.mode)
        if sgn:
            ev.append(Event("slip_to_stick", lambda u, t: sgn * self._rate(prob, u, t, "dx"), -1))
        if self.sup.unilateral:
            ev.append(Event("lift_off", lambda u, t: u[2], -1))
        for kind in self.contacts:
            ev.append(Event(f"{kind}_contact",
                            lambda u, t, kind=kind: prob.contact_gaps(u)[kind], -1))
        return ev

    @staticmethod
    def _rate(prob, u, t, name):
        """d(name)/d(sigma) along the scaled tangent t."""
        return float(prob.gradient(u, name) @ (t * prob.scale))

    def _engine(self, prob, u, t, events, ds=DS_START, folds=True):
        return Continuation(prob, u, t * prob.scale, tol=self.tol, ds=ds, ds_min=DS_MIN,
                            ds_max=DS_MAX, events=events, detect_folds=folds)

    # -- mode selection ----------------------------------------------------------
    def _settle(self, prob, u, d):
        """Choose the admissible mode at u for loading direction d.

        Returns (problem, tangent, stable): stable is False when the admissible
        motion can only start against the loading (a snap is due).
        """
        hint = np.zeros(4)
        hint[3] = d
        for _ in range(3):
            t = tangent(prob, u, hint / prob.scale)
            if prob.mode == "stuck" and self.sup.has_friction:
                obs = prob.observe(u)
                fy_s = prob.scale[2]
                for slip, g in self.sup.friction_margin(obs).items():
                    gp = {"slip_out": self.sup.mu * t[2] + t[1],
                          "slip_in": self.sup.mu * t[2] - t[1]}[slip]
                    if g <= 100 * self.tol * fy_s and gp < 0:
                        prob = prob.with_mode(slip)
                        self._event("stick_to_slip", prob, u, direction=slip)
                        break
                else:
                    return prob, t, True
                continue
            sgn = slip_sign(prob.mode)
            if sgn:
                # orient by the physical motion: the end moves the way it slips
                if sgn * self._rate(prob, u, t, "dx") < 0:
                    t = -t
                return prob, t, bool(t[3] * d > 0)
            return prob, t, True
        return prob, t, True

    # -- the run -------------------------------------------------------------------
    def run(self):
        t0 = time.perf_counter()
        prob = self.m
        u = prob.undeformed()
        self._record(prob, u)
        lam = 0.0
        prev_d = 0
        try:
            for target in self.wp[1:]:
                d = 1 if target > lam else -1
                if prev_d and d != prev_d and slip_sign(prob.mode):
                    prob = prob.with_mode("stuck", prob.observe(u)["dx"])
                    self._event("slip_to_stick", prob, u, reason="loading reversed")
                prev_d = d
                prob, u = self._segment(prob, u, d, target)
                if self.status is not None:
                    break
                lam = target
            else:
                self.status = 0
        except ContinuationError as exc:
            self.status, self.message = -1, f"{TERMINATION_MESSAGES[-1]} {exc}"
        if self.message is None:
            self.message = TERMINATION_MESSAGES[self.status]
        self.wall_time = time.perf_counter() - t0
        return self

    def _segment(self, prob, u, d, target):
        """Load from u toward target; returns the problem and point where it ended."""
        while True:
            prob, t, stable = self._settle(prob, u, d)
            if not stable:
                prob, u = self._snap(prob, u, t, d, cause="unstable slip")
                if self.status is not None:
                    return prob, u
                continue
            eng = self._engine(prob, u, t, self._events(prob, d, target))
            while True:
                if self.steps >= MAX_STEPS:
                    self.status = -3
                    return prob, u
                try:
                    st = eng.step()
                except ContinuationError:
                    if not (self.fallback and prob.method == "shooting"):
                        raise
                    # solver.method = "auto": collocation takes over where the
                    # shooting corrector stalls (large forces: ill-conditioned IVP)
                    prob = prob.as_collocation(u)
                    self._event("method_switch", prob, u, to="collocation")
                    break
                self.steps += 1
                u = st.point.u
                self._record(prob, u, info={"newton_iters": st.point.newton_iters,
                                            **st.point.info})
                if self.progress:
                    self.progress(prob.observe(u)["lam"], len(self.points))
                if st.event is None:
                    continue
                if st.event == "waypoint":
                    return prob, u
                if st.event in ("slip_out", "slip_in"):
                    prob = prob.with_mode(st.event)
                    self._event("stick_to_slip", prob, u, direction=st.event)
                    break
                if st.event == "slip_to_stick":
                    prob = prob.with_mode("stuck", prob.observe(u)["dx"])
                    self._event("slip_to_stick", prob, u, reason="slip velocity reversed")
                    break
                if st.event.endswith("_contact"):
                    self._event(st.event, prob, u, gaps=prob.contact_gaps(u))
                    self.status = 2
                    return prob, u
                if st.event == "lift_off":
                    self._event("lift_off", prob, u)
                    self.status = 1
                    return prob, u
                if st.event == "fold":
                    self._event("fold", prob, u)
                    prob, u = self._snap(prob, u, st.point.tangent, d, cause="fold")
                    if self.status is not None:
                        return prob, u
                    break

    def _snap(self, prob, u, t, d, cause):
        """Jump at fixed control from u to the next equilibrium on the continued branch."""
        before = prob.observe(u)
        lam_star = before["lam"]
        self.unstable.append([])
        events = [Event("landing", lambda v, tt: d * (v[3] - lam_star), +1)]
        sgn = slip_sign(prob.mode)
        if sgn:
            events.append(Event("slip_reversal",
                                lambda v, tt: sgn * self._rate(prob, v, tt, "dx"), -1))
        if self.sup.unilateral:
            events.append(Event("lift_off", lambda v, tt: v[2], -1))
        for kind in self.contacts:
            events.append(Event(f"{kind}_contact",
                                lambda v, tt, kind=kind: prob.contact_gaps(v)[kind], -1))
        eng = self._engine(prob, u, t, events, folds=True)
        length = 0.0
        while length < MAX_SNAP_LENGTH and self.steps < MAX_STEPS:
            st = eng.step()
            self.steps += 1
            length += st.arclength
            v = st.point.u
            self._record(prob, v, branch="unstable")
            if st.event == "landing":
                after = prob.observe(v)
                self._event("snap", prob, v, cause=cause, dy_snap=before["dy"],
                            P_before=before["P"], P_after=after["P"],
                            dx_before=before["dx"], dx_after=after["dx"],
                            force_drop=before["P"] - after["P"])
                self._record(prob, v, info={"landing": True, "newton_iters":
                                            st.point.newton_iters, **st.point.info})
                return prob, v
            if st.event == "fold":
                continue
            if st.event and st.event.endswith("_contact"):
                self._event(st.event, prob, v, gaps=prob.contact_gaps(v), during="snap")
                self.status = 2
                self.message = (f"{TERMINATION_MESSAGES[2]} The jump from control "
                                f"{lam_star:.6g} reaches this contact before any landing.")
                return prob, v
            if st.event in ("slip_reversal", "lift_off"):
                self.status = -2
                self.message = (f"{TERMINATION_MESSAGES[-2]} The jump from control "
                                f"{lam_star:.6g} met {st.event} before landing.")
                return prob, v
        self.status = -2
        self.message = (f"{TERMINATION_MESSAGES[-2]} Searched {length:.3g} of scaled "
                        f"arclength from control {lam_star:.6g}.")
        return prob, u
