"""Damped explicit dynamics of the chain under a quasi-static indentation (paper Sec. II A).

Time stepping: semi-implicit (symplectic) Euler, v += dt F/m, z += dt v, with
viscous damping -gamma m v against the ground. Explicit, as in the paper, and
stable below ``Chain.stable_dt``.

Friction: Amontons-Coulomb at every node in contact (normal force N > 0), with
an exact zero-velocity stick rule (Karnopp's model with its band collapsed to
v = 0): a node at rest stays at rest while the rest of its horizontal force
|F_x| <= mu N, and friction then cancels F_x exactly; otherwise it slides under
-mu N sign(v), and it sticks again (v set to 0) when a step would reverse its
velocity. Why this rule: it gives true sticking with explicit steps. The common
regularised law mu N tanh(v/v_eps) creeps under any load below mu N, and over
10^5 - 10^6 steps that creep would turn a pinned arch into a slowly unfolding one.

Loading: the indented node's height follows the waypoints at ``rate`` (its
horizontal position is held, or free). The loading pauses while the chain
moves much faster than the loading drives it (kinetic energy above that of
ten times the loading speed): a snap then plays out at fixed dy, as the exact
solver's snap rule assumes, and its force drop is measured between the pause
and the resumption. At each waypoint the chain is held until its out-of-balance
force falls below ``settle`` (relative to the force scale), so waypoint rows are
equilibria; rows in between are taken on the fly.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..status import TERMINATION_MESSAGES
from .model import Chain

KE_CHECK = 20          # steps between kinetic-energy checks (cheap enough, fine enough)
CONFIRM = 10           # checks a stick/slip change must hold to be an event
PAUSE_SPEED = 10.0     # pause the loading above this multiple of the loading speed
RESUME_SPEED = 1.0     # resume below this multiple
DROP = 0.05            # a pause whose force falls by more than this fraction is a snap
MAX_SETTLE = 200.0     # time units allowed to settle at a waypoint
RAMP = 2.0             # time units over which the loading speed ramps up from rest and
                       # back down to rest at a waypoint: an impulsive start shakes the
                       # unloaded ends loose, and an abrupt stop releases the damping lag
                       # all at once, so that slipping ends slide past the quasi-static state


@dataclass
class Options:
    """The scene's [chain] table, every key filled: its defaults and meanings live in
    one place, scene.SCHEMA."""
    nodes: int
    stretch: float
    dt: float          # 0: automatic, half the explicit stability limit
    damping: float
    rate: float
    settle: float
    samples: int


class ChainRun:
    """One simulation of a scene on the chain; fills rows, events and states."""

    def __init__(self, scene, opts: Options, progress=None):
        self.scene, self.opts, self.progress = scene, opts, progress
        phi = scene.phi
        self.chain = ch = Chain(phi, opts.nodes, opts.stretch,
                                self_contact=scene.self_contact and scene.phi_deg > 90.0)
        self.dt = opts.dt or ch.stable_dt()
        if self.dt > ch.stable_dt(1.0):
            raise ValueError(f"chain.dt = {self.dt:g} is above the explicit stability limit "
                             f"{ch.stable_dt(1.0):.3g} for these nodes and stretch")
        n = ch.n
        self.c = int(round((scene.s_e + 1.0) / ch.a))
        self.c = min(max(self.c, 1), n - 2)
        self.s_c = -1.0 + self.c * ch.a
        self.z0 = ch.rest_shape()
        self.mu = np.zeros(n)
        self.fixed = np.zeros(n, dtype=bool)
        self.spring = {}
        self.ends = {"left": 0, "right": n - 1}
        self.side = {"left": np.arange(n) < self.c, "right": np.arange(n) > self.c}
        for end, idx in self.ends.items():
            sup = getattr(scene, end)
            kind = sup["support"]
            if kind == "friction":
                self.mu[self.side[end]] = sup["mu"]
            elif kind == "pinned":
                self.fixed[idx] = True
            elif kind == "clamped":
                self.fixed[[idx, idx + (1 if end == "left" else -1)]] = True
            elif kind == "spring":
                self.spring[end] = sup["k"]
        self.free_x = scene.indenter == "free"
        self._skip, self._dmin = 0, None
        self._cw = 2.0 * np.sqrt(ch.kw * ch.mass)      # critical damping of a contact
        self._cs = 2.0 * np.sqrt(ch.ks * ch.a / 2)     # ... and of one spring
        # contact.substrate = false: no substrate below the arch, only under its ends
        self.wall_mask = None
        if not scene.substrate:
            self.wall_mask = np.zeros(n)
            self.wall_mask[[0, -1]] = 1.0
        self.rows, self.events, self.states = [], [], []
        self._end_states = None        # the ends' confirmed states
        self._pending = {}             # end -> (new state, its first observation, count)
        self.status, self.message = 0, ""
        self.handed_back = None        # (dy, waypoints ahead) where on_landing took it back
        self.steps = 0
        from ..linear import K_pin
        self.h = h = (1 - math.cos(phi)) / phi
        self.fscale = 0.1 * float(K_pin(phi)) * h

    def configuration(self, x, y, dy, shift, standing):
        """The nodes laid on a continuous shape: the start of a hand-off from the
        exact solver, to be relaxed (``relax``).

        ``x, y``: the shape sampled finely from s = -1 to 1 (its arc length is
        measured along the samples); ``dy``, ``shift``: the indented point's drop and
        horizontal displacement; ``standing``: for each end that stands on the
        substrate, its (dx, fy), else None (a lifted end, a rolled tip).

        Each segment, of rest length a, lies along the shape's chord; the nodes are
        built outward from the indented node, placed where the indenter holds it.
        Each end node is then moved to where the chain's support puts it: a fixed
        node to its rest place, a standing end to its dx and its static penetration
        fy / k_w, the move spread linearly along the arm. So the ends keep the
        exact dx, and the rest is within O(a^2) of the shape.
        """
        ch, c, z0 = self.chain, self.c, self.z0
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
        s = -1.0 + 2.0 * arc / arc[-1]
        sn = -1.0 + np.arange(ch.n) * ch.a
        d = np.diff(np.interp(sn, s, x) + 1j * np.interp(sn, s, y))
        d *= ch.a / np.abs(d)
        z = np.empty(ch.n, dtype=complex)
        z[c] = (z0[c].real + shift) + 1j * (z0[c].imag - dy)
        z[c + 1:] = z[c] + np.cumsum(d[c:])
        z[:c] = z[c] - np.cumsum(d[:c][::-1])[::-1]
        for end, idx in self.ends.items():
            out = 1.0 if idx > c else -1.0
            if self.fixed[idx]:
                target = z0[idx]
            elif standing.get(end) is not None:
                dx, fy = standing[end]
                target = (z0[idx].real + out * dx) - 1j * fy / ch.kw
            else:
                continue
            arm = np.arange(c, idx + 1) if idx > c else np.arange(idx, c + 1)
            z[arm] += (target - z[idx]) * np.abs(arm - c) / abs(idx - c)
        z[self.fixed] = z0[self.fixed]        # a clamp's second node keeps its angle too
        return z

    def relax(self, z, dy, tol: float = 1e-9, iters: int = 25):
        """The chain's static balance near z at the drop dy, by Newton's method: the
        indented node held (its x free under a free indenter), fixed nodes fixed,
        nodes pressing on a friction substrate stuck where they are, every other
        coordinate free. The springs are stiff (EA / a): a shape laid on the chain
        to O(a^2), its springs at rest length, starts some 30 % off in P at Phi =
        110 deg, and the dynamics would start with a jolt that can slip the ends.
        Returns (z, the relative out-of-balance force, converged); z as given if
        Newton does not converge (the chain then has no balance near z: its own
        fold came earlier)."""
        n = self.chain.n
        fix = np.concatenate([self.fixed, self.fixed])
        fix[n + self.c] = True
        fix[self.c] |= not self.free_x
        fix[:n] |= (z.imag <= 0.0) & (self.mu > 0.0)
        free = ~fix
        zeros = np.zeros(n, dtype=complex)
        base = np.concatenate([z.real, z.imag])

        def balance(q):
            w = base.copy()
            w[free] = q
            zz = w[:n] + 1j * w[n:]
            self._skip = 0                 # evaluate the self-contact every time
            F = self._forces(zz, zeros)[0]
            return np.concatenate([F.real, F.imag])[free], zz

        q = base[free].copy()
        scale = self.fscale
        # the forces' rounding floor: a spring's tension k_s (1 - a/l) u is rounded to
        # about eps k_s a = eps EA, so with stiff springs (EA = 1e8: 1e-8 relative)
        # Newton cannot reach a tol below a few times that
        tol = max(tol, 64.0 * np.finfo(float).eps * self.chain.ks * self.chain.a / scale)
        r, zz = balance(q)
        r0 = float(np.max(np.abs(r)) / scale)
        h = 1e-7 * self.chain.a
        for _ in range(iters):
            if np.max(np.abs(r)) < tol * scale:
                return zz, float(np.max(np.abs(r)) / scale), True
            J = np.empty((len(q), len(q)))
            for k in range(len(q)):
                dq = q.copy()
                dq[k] += h
                J[:, k] = (balance(dq)[0] - r) / h
            try:
                q = q - np.linalg.solve(J, r)
            except np.linalg.LinAlgError:
                break
            r, zz = balance(q)
        return z, r0, False

    # -- one batch of steps ----------------------------------------------------------
    def _forces(self, z, v):
        ch = self.chain
        # Kelvin-Voigt damping of the stiff springs, critical for one spring: the
        # axial oscillations carry the rocking that a sliding end's friction and
        # contact would otherwise pump up (seen at N = 65); statics are unchanged
        F = ch.elastic_forces(z, v, self._cs)
        N = ch.wall_forces(z)
        touch = N > 0.0
        if touch.any():
            # a critically damped contact: without it a sliding end chatters on the
            # stiff penalty wall (hops, friction lost, P noisy by ~10 % at N = 65);
            # statics are unchanged, and the force stays compressive
            N[touch] = np.maximum(N[touch] - self._cw[touch] * v[touch].imag, 0.0)
        if self.wall_mask is not None:
            N = N * self.wall_mask
        F += 1j * N
        if ch.self_contact:
            # the closest non-neighbours cannot come nearer than a before ``_skip``
            # steps at the current top speed: check only then
            if self._skip <= 0:
                Fc, self._dmin = ch.contact_forces(z)
                F += Fc
                vmax = float(np.max(np.abs(v))) + 1e-12
                self._skip = int(min(100, max(0.0, self._dmin - ch.d0) / (2 * vmax * self.dt)))
            self._skip -= 1
        for end, k in self.spring.items():
            i = self.ends[end]
            F[i] -= k * (z[i].real - self.z0[i].real)
        return F, N

    def _step(self, z, v, dy, rate_now, nsteps):
        """nsteps explicit steps; returns z, v, dy and keeps the last step's forces."""
        dt, m, g = self.dt, self.chain.mass, self.opts.damping
        mu, fixed, c = self.mu, self.fixed, self.c
        yc0, xc0 = self.z0[c].imag, self.z0[c].real
        dt_m = dt / m
        for _ in range(nsteps):
            F, N = self._forces(z, v)
            Fd = F - g * m * v
            vn = v + dt_m * Fd
            fr = np.zeros(len(z))
            # Amontons-Coulomb at the (few) nodes in contact with friction
            for i in np.flatnonzero(N * mu):
                vx, Fx, fm = v[i].real, Fd[i].real, mu[i] * N[i]
                if vx == 0.0:
                    if abs(Fx) <= fm:             # stays stuck: friction cancels Fx
                        fr[i], vxn = -Fx, 0.0
                    else:                          # starts to slide against mu N
                        fr[i] = -math.copysign(fm, Fx)
                        vxn = dt_m[i] * (Fx + fr[i])
                else:
                    fr[i] = -math.copysign(fm, vx)
                    vxn = vx + dt_m[i] * (Fx + fr[i])
                    if vxn * vx < 0.0:             # a step would reverse it: it sticks
                        vxn = 0.0
                vn[i] = vxn + 1j * vn[i].imag
            vn[fixed] = 0.0
            dy += rate_now * dt
            vn[c] = (vn[c].real if self.free_x else 0.0) - 1j * rate_now
            v = vn
            z = z + dt * v
            z[c] = (z[c].real if self.free_x else xc0) + 1j * (yc0 - dy)
        self.steps += nsteps
        self._last = (F, N, fr, self._dmin)
        return z, v, dy

    # -- observation -------------------------------------------------------------------
    def observe(self, z, v, dy):
        F, N, fr, dmin = self._last
        c, n = self.c, self.chain.n
        obs = {"dy": float(dy), "P": float(F[c].imag),
               "Q": float(-F[c].real) if not self.free_x else 0.0, "x_p": float(z[c].real)}
        oob = F + fr          # out-of-balance force without the damping to ground (the
                              # spring and contact dashpots act only while moving)
        oob[self.fixed] = 0.0
        oob[c] = 0.0 if not self.free_x else oob[c].real
        obs["residual"] = float(np.sum(np.abs(oob)) / max(abs(obs["P"]), self.fscale))
        for end, idx in self.ends.items():
            out = 1.0 if end == "right" else -1.0
            side = self.side[end]
            fx = float(np.sum(fr[side])) * out
            fy = float(np.sum(N[side]))
            R = -(F[self.fixed & side]).sum() if np.any(self.fixed & side) else 0.0
            if end in self.spring:
                fx += -self.spring[end] * (z[idx].real - self.z0[idx].real) * out
            fx += float(np.real(R)) * out
            fy += float(np.imag(R))
            kind = getattr(self.scene, end)["support"]
            vout = self._contact_velocity(v, N, side, idx) * out
            if kind in ("pinned", "clamped"):
                state = kind
            elif fy <= 0.0:
                state = "lifted"
            elif kind == "spring":
                state = "spring"
            elif kind == "frictionless" or self.mu[idx] == 0.0:
                state = "sliding_free"
            else:
                state = "stuck" if vout == 0.0 else ("slip_out" if vout > 0 else "slip_in")
            obs.update({f"fx_{end}": fx, f"fy_{end}": fy,
                        f"dx_{end}": float((z[idx].real - self.z0[idx].real) * out),
                        f"state_{end}": state})
        obs["theta_end"] = float(-np.angle(z[-1] - z[-2]))   # clockwise from +x
        obs["dmin"] = dmin
        obs["ke"] = float(0.5 * np.sum(self.chain.mass * np.abs(v) ** 2))
        obs["touching"] = [int(i) for i in np.nonzero(N > 0)[0] if i not in (0, n - 1)]
        return obs

    @staticmethod
    def _contact_velocity(v, N, side, idx) -> float:
        """The horizontal velocity that says whether an end sticks or slips: that of
        the side's node pressed hardest on the substrate (the end node, unless none
        touches). An end rolling onto its rod hands its contact from node to node:
        the end node, unloading, slides at its own friction limit and then lifts,
        free to move with the curling tail, and a node rolling down lands moving,
        lightly pressed, until friction stops it; the end's contact is the node
        that carries it."""
        pressed = np.where(side, N, 0.0)
        i = int(np.argmax(pressed)) if pressed.max() > 0.0 else idx
        return float(v[i].real)

    def record(self, z, v, dy, o=None, **info):
        """A row of the state (z, v, dy); ``o`` its observation, if already made (and
        then already checked for events by the loading loop)."""
        fresh = o is None
        o = self.observe(z, v, dy) if fresh else o
        row = {"dy": o["dy"], "P": o["P"], "Q": o["Q"], "x_p": o["x_p"],
               "theta_end": o["theta_end"], "model": "chain", "method": "chain",
               "residual": o["residual"], "ke": o["ke"]}
        for end in ("left", "right"):
            for k in ("fx", "fy", "dx", "state"):
                row[f"{k}_{end}"] = o[f"{k}_{end}"]
        for k in ("fx", "fy", "dx", "state"):
            row[k] = row[f"{k}_right"]
        row.update(info)
        if fresh:
            self._events_from(o, settled=bool(info.get("settled")))
        self.rows.append(row)
        self.states.append(z.copy())
        return o

    def _event(self, kind, o, **extra):
        ev = {"kind": kind, "dy": float(o["dy"]), "P": float(o["P"]), "fx": o["fx_right"],
              "fy": o["fy_right"], "dx": o["dx_right"],
              "located": f"to one check, {KE_CHECK} time steps, once held for {CONFIRM}"}
        ev.update(extra)
        self.events.append(ev)

    def _events_from(self, o, settled=False):
        """Events between the last observation and o: every KE_CHECK steps while
        loading, so they are placed to ~rate KE_CHECK dt in dy, not to a sample.
        A settled state (at rest at a waypoint) confirms a change at once."""
        now = {end: o[f"state_{end}"] for end in ("left", "right")}
        if self._end_states is None:
            self._end_states = now
        for end in ("left", "right"):
            a, b = self._end_states[end], now[end]
            if b == a:
                self._pending.pop(end, None)
                continue
            # a change counts once it has held for CONFIRM checks (an end at the
            # friction limit flickers between stick and slip at the step level);
            # it is placed at its first observation
            state, first, count = self._pending.get(end, (b, o, 0))
            if state != b:
                state, first, count = b, o, 0
            self._pending[end] = (state, first, count + 1)
            if count + 1 < (1 if settled else CONFIRM):
                continue
            self._end_states[end] = b
            del self._pending[end]
            if a == "stuck" and b.startswith("slip"):
                self._event("stick_to_slip", first, end=end, direction=b)
            elif a.startswith("slip") and b == "stuck":
                self._event("slip_to_stick", first, end=end)
        if o["touching"] and not any(e["kind"] == "substrate_contact" for e in self.events):
            s = -1.0 + o["touching"][0] * self.chain.a
            self._event("substrate_contact", o, s=s, followed=True)
        if (o["dmin"] is not None and o["dmin"] < self.chain.d0
                and not any(e["kind"] == "self_contact" for e in self.events)):
            self._event("self_contact", o, distance=o["dmin"], followed=True)

    # -- the protocol ----------------------------------------------------------------
    def run(self, start=None, on_landing=None):
        """Follow the scene's path from the stress-free chain; or, with ``start`` =
        (z, dy, path), from the configuration z at rest at dy along ``path`` (its
        first waypoint dy): a hand-off from the exact solver (handoff.py).

        ``on_landing(run, z, dy)``, if given, is asked after each snap has settled
        (the chain at rest at dy); if it answers True, the run ends there
        (``handed_back`` = (dy, the waypoints still ahead)): the exact solver takes
        the path on (handoff.py)."""
        t0 = time.perf_counter()
        if start is None:
            z, dy, path = self.z0.copy(), 0.0, list(self.scene.path)
        else:
            z, dy, path = np.array(start[0], dtype=complex), float(start[1]), list(start[2])
        v = np.zeros(self.chain.n, dtype=complex)
        self._last = (np.zeros(self.chain.n, complex), np.zeros(self.chain.n),
                      np.zeros(self.chain.n), None)
        z, v, dy = self._step(z, v, dy, 0.0, 1)
        self.record(z, v, dy)
        rate, dt = self.opts.rate, self.dt
        ke_pause = 0.5 * 2.0 * (PAUSE_SPEED * rate) ** 2
        ke_resume = 0.5 * 2.0 * (RESUME_SPEED * rate) ** 2
        loaded = False
        t_go = 0.0                            # when the loading last started from rest
        for i, target in enumerate(path[1:], start=1):
            peak = self.observe(z, v, dy)     # the largest force of this leg so far
            sign = 1.0 if target > dy else -1.0
            # the loading comes to rest only where it must: at a reversal or the end;
            # a waypoint on the way is passed at speed (stopping there would let
            # slipping ends slide past the quasi-static state, see RAMP)
            stop = i == len(path) - 1 or (path[i + 1] - target) * sign < 0
            spacing = abs(target - dy) / self.opts.samples
            next_sample = dy + sign * spacing
            while sign * (target - dy) > 0:
                speed = self._speed(abs(target - dy), self.steps * dt - t_go, stop)
                # full steps at the loading speed, then one partial step onto the
                # waypoint: slowing a whole batch down would jerk the indenter
                left = abs(target - dy) / (speed * dt)
                if left >= 1.0:
                    k, now = int(min(KE_CHECK, math.floor(left))), speed
                else:
                    k, now = 1, abs(target - dy) / dt
                z, v, dy = self._step(z, v, dy, sign * now, k)
                if sign * (target - dy) < 1e-12 * max(1.0, abs(target)):
                    dy = target               # arrived (up to rounding)
                o = self.observe(z, v, dy)
                self._events_from(o)
                if not np.all(np.isfinite(z)):
                    return self._end(-3, "The chain blew up (non-finite positions): reduce "
                                         "chain.dt.", t0)
                if o["ke"] > ke_pause:
                    z, v, ok = self._snap(z, v, dy, peak, ke_resume)
                    peak = self.observe(z, v, dy)
                    if not ok:
                        return self._end(-2, "A dynamic transient did not settle within "
                                             f"{MAX_SETTLE:g} time units.", t0)
                    if (on_landing is not None and self.rows[-1].get("landing")
                            and on_landing(self, z, dy)):
                        self.handed_back = (dy, path[i:])
                        return self._end(0, "The chain landed from its jump and handed "
                                            "the path back to the exact elastica.", t0)
                    continue
                cap = self.scene.max_force
                if cap is not None and sign > 0 and o["P"] >= cap and o["ke"] < ke_resume:
                    # only a chain moving with the loading: a snap's transient is no force
                    self.record(z, v, dy, o)
                    self._event("max_force", o, max_force=cap)
                    return self._end(4, TERMINATION_MESSAGES[4], t0)
                if sign * (dy - next_sample) >= 0 and sign * (target - dy) > 0.5 * spacing:
                    self.record(z, v, dy, o)
                    next_sample += sign * spacing
                    loaded = loaded or o["P"] > self.fscale
                    # a hop during a snap's aftermath is not a lift-off: only a chain
                    # moving no faster than the loading can have lifted off
                    if loaded and o["ke"] < ke_resume and self._lifted(self.rows[-1]):
                        lifted = [e for e in ("left", "right")
                                  if self.rows[-1][f"state_{e}"] == "lifted"]
                        self._event("lift_off", o, end=lifted[0] if len(lifted) == 1
                                    else "both")
                        return self._end(1, TERMINATION_MESSAGES[1], t0)
                    if self.progress:
                        self.progress(dy, len(self.rows))
                if sign * o["P"] > sign * peak["P"]:
                    peak = o
            dy = target
            self.record(z, v, dy, waypoint=True)          # on arrival, still moving
            if stop:
                z, v, ok = self._hold(z, v, dy)
                self.record(z, v, dy, waypoint=True, settled=ok)
                t_go = self.steps * dt
                if not ok:
                    return self._end(-1, f"The chain did not settle to {self.opts.settle:g} "
                                         f"at waypoint dy = {target:g} within {MAX_SETTLE:g} "
                                         "time units.", t0)
        return self._end(0, TERMINATION_MESSAGES[0], t0)

    def _speed(self, remaining, t, stop):
        """Loading speed: up from rest over RAMP, at ``rate``, then, if the loading
        stops at this waypoint, down at constant deceleration to rest there (never
        below 1e-3 rate: it must arrive)."""
        rate = self.opts.rate
        up = min(1.0, t / RAMP + 0.05)
        down = math.sqrt(2.0 * remaining / (rate * RAMP)) if stop else 1.0
        return rate * max(min(up, down, 1.0), 1e-3)

    def _lifted(self, row):
        return any(row[f"state_{e}"] == "lifted" for e in ("left", "right"))

    def _hold(self, z, v, dy):
        """Integrate at fixed dy until the out-of-balance force is below settle."""
        t_end = self.steps * self.dt + MAX_SETTLE
        while self.steps * self.dt < t_end:
            z, v, dy = self._step(z, v, dy, 0.0, 200)
            if self.observe(z, v, dy)["residual"] < self.opts.settle:
                return z, v, True
        return z, v, False

    def _snap(self, z, v, dy, peak, ke_resume):
        """A dynamic transient at fixed dy; a snap if the force drops from the peak of
        the leg. The snap's ``dy_snap`` is where the force peaked (the onset of the
        instability, the exact solver's snap point); ``dy_landing`` is where the
        loading paused: the unstable slip grows from rest, slowly at first, while
        the loading goes on."""
        t_end = self.steps * self.dt + MAX_SETTLE
        calm = 0.0          # how long the chain has been slow: a turning point of an
        while self.steps * self.dt < t_end:     # oscillation is slow for an instant only
            z, v, dy = self._step(z, v, dy, 0.0, KE_CHECK)
            after = self.observe(z, v, dy)
            calm = calm + KE_CHECK * self.dt if after["ke"] < ke_resume else 0.0
            if calm >= RAMP:
                break
        else:
            return z, v, False
        if peak["P"] - after["P"] > DROP * abs(peak["P"]):
            self._event("snap", after, cause="dynamic", dy_snap=peak["dy"], dy_landing=dy,
                        P_before=peak["P"], P_after=after["P"],
                        dx_before=peak["dx_right"], dx_after=after["dx_right"],
                        force_drop=peak["P"] - after["P"],
                        # the ends that moved in the jump (the states are not sampled
                        # during it): more than a thousandth of the arch's height
                        ends_slipping=[e for e in ("left", "right")
                                       if abs(after[f"dx_{e}"] - peak[f"dx_{e}"]) > 1e-3 * self.h],
                        dx_left_before=peak["dx_left"], dx_left_after=after["dx_left"],
                        dx_right_before=peak["dx_right"], dx_right_after=after["dx_right"])
            self.record(z, v, dy, landing=True)
        return z, v, True

    def _end(self, status, message, t0):
        self.status, self.message = status, message
        self.wall_time = time.perf_counter() - t0
        return self
