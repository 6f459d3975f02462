"""The symmetric arch, solved on its right half (theta(0) = 0 at the indenter).

Unknowns ``u = (q0, f_x, f_y, lam)``: the end's free parameter (its tangent
angle for a moment-free end, its curvature for a clamped one), the
substrate's force on the right end, and the control ``lam`` (dy under
displacement control, P = 2 f_y under force control). The three equations:

    theta(0; q) = 0                       symmetry at the indented point
    support condition (supports.py)      one per mode of the end
    dy(q) - lam = 0   or   2 f_y - lam    the control

``q = (q0, f_x, f_y)`` fixes the whole shape through the initial-value
problem from the end, so an arclength constraint on u alone is a constraint
on the solution: this is why the scalar unknowns suffice.

Geometry: the undeformed half arch spans ``x0 = sin(phi)/phi`` and rises
``h = (1 - cos phi)/phi``; ``dx`` is the outward displacement of the end and
``dy`` the drop of the indented point (paper Eqs. 1-2).

An end whose tangent comes down to the substrate (theta -> pi: deep arches
folding inward) *rolls* on it (``rolling``). It then touches at an arc length
``s_c = u[0] < 1`` with theta = pi, and the tail beyond is force-free: a
stress-free arc of curvature phi that curls up off the substrate. A point force
carries no moment, so kappa(s_c) = phi too: the segment's end state is known
and its length s_c is the unknown instead of the end's angle. Rolling without
slip keeps ``x_c + s_c`` fixed (the material point at the contact is at rest),
so the end's ``dx`` is that of the *anchor* x_c + s_c - 1, which is the tip's
dx at the onset (s_c = 1) and what friction acts on.

A *hinged* (pinned) end whose tangent comes down to the substrate cannot roll:
the hinge holds its tip. It is *pressed* (``pressed``) instead: the rod beside
the hinge leans on the substrate, and that push and the hinge's pull form a
couple, so that in the limit of a point hinge the end is held at theta = pi by
a reaction moment, like a clamp; its curvature ``u[0]`` is then the unknown.
The constraint is one-sided (theta_end <= pi), so the moment has one sign: the
bending moment kappa_end - phi <= 0 (the Lagrange multiplier's). The hinge is
released when it returns to zero. The rod beside it rises as kappa_end s^2 / 2,
so where kappa_end reaches 0 it comes down onto the substrate and *lies* on it
(``lying``): flat from the hinge to s_c = ``u[0]``, where the loaded segment
leaves the substrate with theta = pi and kappa = 0 (the flat rod's moment, -phi,
is carried by the couple at the hinge). The segment's end state is known and its
length s_c is the unknown, as for a rolling end; the hinge sits at the contact
abscissa minus the flat length 1 - s_c. The substrate's push at s_c is the end's
f_y, and the rod leaves the substrate as f_y (s_c - s)^3 / 6: where f_y returns to
0 it would peel, a contact the model does not follow. When s_c returns to 1 the
hinge is pressed again.

Symmetric states can lose stability to antisymmetric (sidesway) modes, which
the half arch cannot represent. ``antisymmetric_det`` is the determinant of the
full arch's Jacobian restricted to antisymmetric perturbations, assembled from
the same shot at no extra integration: its sign change is a symmetry-breaking
branch point.
"""
from __future__ import annotations

import numpy as np

from . import ode
from .arch import (ArchModel, Segment, along_substrate, lying_substrate_gap,
                   rolled_substrate_gap, smallest, substrate_gap, with_dips)
from .collocated import Collocated, first_mesh
from .supports import holds_nothing_sideways


def _simpson(f, s):
    """Composite Simpson rule on an odd number of equally spaced samples."""
    h = (s[-1] - s[0]) / (len(s) - 1)
    return h / 3.0 * (f[0] + f[-1] + 4.0 * f[1:-1:2].sum() + 2.0 * f[2:-1:2].sum())


class HalfArch(ArchModel):
    """Physics of the half arch for one set of modes; a problem for the engine.

    Corrected by Newton on the shooting map (``method = "shooting"``).
    The one end ``"right"`` stands for both: the left one is its mirror image.
    """

    ends = ("right",)
    symmetric = True
    rolling = False            # the end rolls on the substrate (module docstring)
    pressed = False            # a hinged end held at theta = pi by the substrate
    lying = False              # ... and the rod beside it lies flat on the substrate
    # The tip sits on the axis against its mirror image (a folded arch released
    # until its contact rolled back to the tip). Stuck there, it can only leave
    # outward: the mirror blocks inward motion with whatever push N >= 0 it
    # takes, so only the outward friction limit applies.
    at_axis = False
    checks_sidesway = True     # ends_touching.py turns it off

    def __init__(self, phi, support, control, tol, mode=None, dx_stick=0.0, indenter="held"):
        super().__init__(phi, {"right": support}, control, tol,
                         None if mode is None else {"right": mode}, {"right": dx_stick})
        self.support = support
        self.indenter = indenter
        self.seg = Segment(phi, 1.0, support)
        self._rescale()

    def _rescale(self):
        self.scale = np.array([self.ang, self.fh, self.f, self.lam_scale])
        self.residual_scale = np.array([self.ang, self.horizontal_scale("right"),
                                        self.lam_scale])

    @property
    def mode(self):
        return self.modes["right"]

    def undeformed(self) -> np.ndarray:
        return np.array([self.seg.end_param0(), 0.0, 0.0, 0.0])

    def with_modes(self, modes=None, dx_stick=None):
        new = super().with_modes(modes, dx_stick)
        if new.at_axis and new.modes["right"] != "stuck":
            new.at_axis = False              # slipping outward or free, the tip leaves the axis
        return new

    def can_roll(self, end="right") -> bool:
        """Moment-free unilateral ends roll; hinges, clamps and springs stop at contact,
        and so does collocation (its boundary-value problem has the tip's conditions).
        A spring end rolls on the full arch (``switch_rolling``)."""
        return (self.support.kind in ("friction", "frictionless", "spring")
                and self.seg.free == "theta" and self.method == "shooting")

    def can_press(self, end="right") -> bool:
        """Hinged ends press on the substrate (module docstring); shot, not collocated."""
        return (self.support.kind == "pinned" and self.seg.free == "theta"
                and self.method == "shooting")

    def press_margin(self, u, end="right") -> float:
        """Minus the pressed end's bending moment, phi - kappa_end: >= 0 while the
        substrate holds it, 0 when the hinge is released."""
        return self.phi - float(u[0])

    def switch_pressed(self, u, end="right"):
        """The same state with the end pressed (theta_end = pi, kappa_end free) or
        released (a hinge again): at the switch kappa_end = phi and theta_end = pi."""
        new = self.with_modes()
        new.pressed = not self.pressed
        new.seg = (along_substrate(self.phi, 1.0, self.support) if new.pressed else Segment(self.phi, 1.0, self.support))
        v = np.array(u, dtype=float)
        v[0] = self.phi if new.pressed else np.pi
        return new, v

    def lie_margin(self, u, end="right") -> float:
        """How much rod lies flat beside the pressed hinge (0: none, pressed again)."""
        return 1.0 - float(u[0])

    def switch_lying(self, u, end="right"):
        """Pressed (kappa_end = 0) <-> lying (s_c = 1): the same state."""
        new = self.with_modes()
        new.lying = not self.lying
        v = np.array(u, dtype=float)
        v[0] = 1.0 if new.lying else 0.0
        return new, v

    def with_rolling(self, rolling: bool):
        new = self.with_modes()
        new.rolling = rolling
        return new

    def unroll_margin(self, u, end="right") -> float:
        """How much rod lies beyond the contact (0: it has rolled back to the tip)."""
        return 1.0 - float(u[0])

    def switch_rolling(self, u, end="right"):
        """The same state in the other end geometry: tip (theta_end = pi) <-> rolling (s_c = 1).
        A spring end's tail is pulled by the spring, a geometry the full arch has
        (spring_tail.py): the full arch takes over there, with both ends rolled."""
        if self.support.kind == "spring":
            from .full_arch import FullArch
            full, v = FullArch.from_half(self, u)
            for e in ("right", "left"):
                full, v = full.switch_rolling(v, e)
            return full, v
        new = self.with_rolling(not self.rolling)
        v = np.array(u, dtype=float)
        v[0] = np.pi if self.rolling else 1.0
        return new, v

    def tip_x(self, u) -> float:
        """Abscissa of the tip; rolling, that of the free tail's tip."""
        x_end = -float(self.observe(u)["_x_load"])
        if self.lying:                 # the hinge, inward of the contact
            return x_end - (1.0 - float(u[0]))
        if not self.rolling:
            return x_end
        return x_end + float(ode.rolled_tail(self.phi, 1.0 - float(u[0]), 1)[2][-1])

    def _segment_for(self, u):
        """The loaded segment and its shooting parameters at u."""
        if self.lying:
            return (along_substrate(self.phi, float(u[0]), self.support),
                    np.array([0.0, u[1], u[2]]))
        if not self.rolling:
            return self.seg, u[:3]
        return Segment(self.phi, float(u[0]), self.support), np.array([np.pi, u[1], u[2]])

    # Under solver.method = "auto" the shooting map refuses to work where it amplifies
    # the integration error beyond tol (large forces: growth ~ exp(sqrt(f))), so that
    # collocation takes over; None disables the check (explicit shooting, collocation).
    max_amplification = None

    @property
    def _anchored(self) -> bool:
        """The end's dx is the anchor's: the contact plus the rod beyond it."""
        return self.rolling or self.lying

    def _evaluate(self, u, rtol, method=None):
        if self.rolling or self.lying:
            shot = self._shoot_rolled("right", float(u[0]), u[1], u[2], rtol, method,
                                      lying=self.lying)
        else:
            shot = self._shoot(self.seg, u[:3], rtol, method)
        y0, d0 = shot.y0, shot.dy0
        if self.max_amplification is not None and shot.method != "verify":
            amp = float(np.max(np.abs(d0 * self.scale[:3])))
            if amp > self.max_amplification:
                raise FloatingPointError(
                    f"shooting is ill-conditioned here: it amplifies errors {amp:.3g}-fold")
        free_theta = self.seg.free == "theta"
        obs = {"theta0": y0[0], "kappa0": y0[1], "fx_right": u[1], "fy_right": u[2],
               "dx_right": -y0[2] - self.x0, "dy": self.h - y0[3], "P": 2.0 * u[2],
               "lam": u[3], "Q": 0.0, "x_p": 0.0,
               "theta_end_right": u[0] if free_theta else self.seg.theta_end,
               "kappa_end_right": self.phi if free_theta else u[0]}
        if self.rolling or self.lying:
            obs.update(dx_right=obs["dx_right"] + u[0] - 1.0, theta_end_right=np.pi,
                       kappa_end_right=0.0 if self.lying else self.phi, s_contact=u[0])
        obs["_x_load"] = y0[2]      # x(0) - x(end or contact): places the shape
        for k in ("fx", "fy", "dx", "theta_end", "kappa_end"):
            obs[f"{k}_left"] = obs[f"{k}_right"]
        e = np.eye(4)
        g = {"theta0": np.append(d0[0], 0.0), "kappa0": np.append(d0[1], 0.0),
             "fx_right": e[1], "fy_right": e[2],
             "dx_right": np.append(-d0[2], 0.0) + (e[0] if self._anchored else 0.0),
             "dy": np.append(-d0[3], 0.0), "lam": e[3], "P": 2.0 * e[2],
             "_d0": d0}
        return obs, g

    def _equations(self, obs, g):
        return [(obs["theta0"], g["theta0"]), self.end_condition("right", obs, g),
                self.control_equation(obs, g)]

    # -- symmetry breaking --------------------------------------------------------
    def antisymmetric_matrix(self, u):
        """Scaled Jacobian of the full arch on antisymmetric perturbations.

        Unknowns (dq0, dfx, dfy, dx_p) with the left end's perturbation minus
        the right one's (each in its own mirrored frame) and the load point's
        horizontal shift dx_p; rows: curvature continuity, equal heights of the
        ends, the end condition, and the indenter (held: dx_p = 0; free: the
        horizontal reaction Q = 0).
        """
        obs, g = self.evaluate(u)
        d0 = g["_d0"]
        gg = {"fx_right": np.array([0.0, 1.0, 0.0, 0.0]), "fy_right": np.array([0.0, 0.0, 1.0, 0.0]),
              "dx_right": np.append(-d0[2], 1.0) + (np.eye(4)[0] if self._anchored else 0.0)}
        _, dh = self.end_condition("right", obs, gg)
        # Where the ends carry no horizontal force (frictionless, or a spring of
        # k = 0), a free indenter holds nothing sideways: the arch's rigid slide
        # is a null vector at every state (Q = 0 was the end's f_x = 0 again),
        # and the determinant was zero all along, so a sway went unseen (a 150
        # deg frictionless arch swayed at dy = 0.0166 and the run went on
        # symmetric). The load point held fixes the slide, and Q = 0 follows
        # from the arch's horizontal balance: the sway is the free indenter's.
        held = self.indenter == "held" or holds_nothing_sideways(self.support)
        ind = np.array([0.0, 0.0, 0.0, 1.0]) if held else gg["fx_right"]
        A = np.vstack([np.append(d0[1], 0.0), np.append(d0[3], 0.0), dh, ind])
        cs = np.array([self.ang, self.fh, self.f, self.a])
        rs = np.array([1.0, self.a, self.horizontal_scale("right"), self.a if held else self.fh])
        return A * cs / rs[:, None], cs

    def antisymmetric_det(self, u) -> float:
        return float(np.linalg.det(self.antisymmetric_matrix(u)[0]))

    def sway_stable(self, u):
        """Whether the symmetric state u is stable to sidesway: its antisymmetric
        determinant has the stress-free arch's sign (an even number of crossings
        since, none as far as the sign can tell). None where the sign has no
        stress-free reference on the same branch: a pressed, lying or rolled
        geometry (the stress-free arch has none of them), or an end whose mode is
        not the one it stands in at rest (a friction end slipping, or stuck
        elsewhere than where it stood; a lifted end): the determinant's form
        changes with the mode. Along one geometry the ``branch_point`` event
        tracks the sign; this is for a path that comes back into the stress-free
        arch's geometry, where the sign starts afresh."""
        at_rest = (self.mode != "lifted" and (not self.support.has_friction or (
            self.mode == "stuck" and self.dx_stick["right"] == 0.0)))
        if (type(self) is not HalfArch or not at_rest or self.pressed or self.lying
                or self.rolling or self.at_axis or not self.checks_sidesway):
            return None
        ref = self.antisymmetric_det(self.undeformed())
        return bool(np.sign(self.antisymmetric_det(u)) == np.sign(ref))

    def antisymmetric_mode(self, u):
        """Unit null vector (unscaled) of the antisymmetric matrix: the sidesway mode."""
        A, cs = self.antisymmetric_matrix(u)
        v = np.linalg.svd(A)[2][-1] * cs
        return v / np.linalg.norm(v / cs)

    # -- shapes and contact -------------------------------------------------------------
    def _half_shape(self, u, n, rtol=None):
        seg, q = self._segment_for(u)
        s, th, ka, x, z = seg.shape(q, rtol or max(self.rtol, 1e-10), n, self.shots)
        xe = -float(self.observe(u)["_x_load"])       # abscissa of the end (or contact)
        if self.rolling or self.lying:
            tail = ode.lying_tail if self.lying else ode.rolled_tail
            sig, tht, xt, zt = tail(self.phi, 1.0 - seg.length, n)
            s, th = np.concatenate([s, seg.length + sig]), np.concatenate([th, tht])
            x, z = np.concatenate([x, xt]), np.concatenate([z, zt])
        return s, th, xe + x, z

    def _gaps(self, u, n):
        """Signed gaps, both > 0 while the arch is clear of contact, each with
        where it is smallest (``contact_where``):

        * ``self``: min over s of x(s)/s, the distance of the half arch from the
          symmetry axis (where its mirror image lies) relative to s; it tends to
          1 at s = 0 and equals the ends' half gap at s = 1;
        * ``substrate``: min over s of y(s)/(1 - s); it tends to sin(theta_end)
          at the end, and is the indented point's height at s = 0. Rolling, it
          is min of y(s)/(s_c - s)^2 over the loaded segment, which tends to
          phi/2 at the contact, where the rod is tangent to the substrate
          (the tail curls up and cannot touch). Pressed, it is min of
          y(s)/(1 - s)^2, which tends to kappa_end/2 at the hinge.
        """
        s, th, xa, z = self._half_shape(u, n, self.rtol)
        with np.errstate(divide="ignore", invalid="ignore"):
            gx = np.where(s > 0, xa / np.where(s > 0, s, 1.0), 1.0)
            if self.at_axis:     # the tip itself is on the axis: measure from it
                gx = np.where(s <= 0.5, gx, xa / np.where(s < 1, 1.0 - s, 1.0))
                gx[-1] = -np.cos(th[-1])
        gap_self = smallest(gx, s, xa, z)
        s, th, xa, z = with_dips(s, th, xa, z)
        if self.rolling:       # the tail curls up and cannot touch
            sub = s <= u[0]
            gz = rolled_substrate_gap(s, z, float(u[0]), self.phi)[sub]
        elif self.lying:       # leaves the substrate at s_c as f_y (s_c - s)^3 / 6
            sub = s <= u[0]
            gz = lying_substrate_gap(s, z, float(u[0]), float(u[2]))[sub]
        elif self.pressed:     # tangent at the hinge, the rod rising as kappa_end s^2 / 2
            sub = np.ones(len(s), dtype=bool)
            gz = rolled_substrate_gap(s, z, 1.0, float(u[0]))
        else:
            sub = np.ones(len(s), dtype=bool)
            gz = substrate_gap(s, z, 1.0, th[-1])
        return {"self": gap_self, "substrate": smallest(gz, s[sub], xa[sub], z[sub])}

    def energy(self, u, n: int = 401) -> float:
        """Bending energy of the whole arch, 2 * int_0^1 (kappa - phi)^2 / 2 ds (B = 1)."""
        seg, q = self._segment_for(u)     # a rolling end's tail is stress-free
        s, th, ka, x, z = seg.shape(q, max(self.rtol, 1e-12), n, self.shots)
        flat = self.phi ** 2 * (1.0 - seg.length) if self.lying else 0.0   # kappa = 0 there
        return float(_simpson((ka - self.phi) ** 2, s)) + flat

    def shape(self, u, n: int = 101):
        """Full arch (mirror of the half) in substrate coordinates: x, y arrays."""
        s, th, xr, yr = self._half_shape(u, n)
        return np.concatenate([-xr[::-1], xr[1:]]), np.concatenate([yr[::-1], yr[1:]])

    def as_collocation(self, u) -> "HalfArchCollocation":
        """The same problem corrected by collocation, seeded with the solution at u."""
        from ..numerics.collocation import Corrector
        s, th, ka, x, z = self.seg.shape(u[:3], self.rtol, 201, self.shots)
        new = HalfArchCollocation(self.phi, self.support, self.control, self.tol, self.mode,
                                  self.dx_stick["right"], indenter=self.indenter)
        new.max_amplification = None
        new.shots, new.shot_counts = self.shots, self.shot_counts
        new.corrector = Corrector(new._bvp, s, np.vstack([th, ka, x, z]), self.tol)
        return new


class HalfArchCollocation(Collocated, HalfArch):
    """The same half arch, corrected by collocation (scipy's solve_bvp).

    State (theta, kappa, x, z) on s in [0, 1] with x, z measured from the end,
    parameters p = (f_x, f_y, lam). Tangents and event rates still come from
    the variational equations of the shooting map at the converged point: they
    steer the predictor only, the corrector alone fixes each point.
    """

    def __init__(self, *args, corrector=None, **kw):
        super().__init__(*args, **kw)
        from ..numerics.collocation import Corrector
        self._iq = 0 if self.seg.free == "theta" else 1   # which end value is unknown
        self._build_bvp()
        if corrector is None:
            # the stress-free arc on a mesh fine enough for collocation at tol
            s = first_mesh(self.tol)
            y0 = np.vstack([self.phi * s, np.full_like(s, self.phi),
                            (np.sin(self.phi * s) - np.sin(self.phi)) / self.phi,
                            (np.cos(self.phi * s) - np.cos(self.phi)) / self.phi])
            corrector = Corrector(self._bvp, s, y0, self.tol)
        self.corrector = corrector

    def _build_bvp(self):
        from ..numerics.collocation import BVP
        self._bvp = BVP(self._fun, self._fun_jac, self._bc, self._bc_jac,
                        lambda ya, yb, p: np.array([yb[self._iq], p[0], p[1], p[2]]),
                        self._select_jac, lambda u: np.asarray(u[1:4], dtype=float))

    # -- the BVP ---------------------------------------------------------------
    @staticmethod
    def _fun(s, y, p):
        return ode.rhs(s, y, p[0], p[1])

    @staticmethod
    def _fun_jac(s, y, p):
        th = y[0]
        c, sn = np.cos(th), np.sin(th)
        m = y.shape[1]
        dfdy = np.zeros((4, 4, m))
        dfdy[0, 1] = 1.0
        dfdy[1, 0] = p[0] * c - p[1] * sn
        dfdy[2, 0] = -sn
        dfdy[3, 0] = -c
        dfdp = np.zeros((4, 3, m))
        dfdp[1, 0] = sn
        dfdp[1, 1] = c
        return dfdy, dfdp

    def _obs_z(self, ya, yb, p):
        """Observables and their gradients in z = (ya, yb, p) (11 entries)."""
        e = np.eye(11)
        obs = {"fx_right": p[0], "fy_right": p[1], "dx_right": -ya[2] - self.x0,
               "dy": self.h - ya[3], "P": 2 * p[1], "lam": p[2]}
        g = {"fx_right": e[8], "fy_right": e[9], "dx_right": -e[2], "dy": -e[3], "P": 2 * e[9],
             "lam": e[10]}
        return obs, g

    def _bc(self, ya, yb, p):
        obs, g = self._obs_z(ya, yb, p)
        h, _ = self.end_condition("right", obs, g)
        c, _ = self.control_equation(obs, g)
        # the end's known value: kappa = phi (moment-free) or theta = phi (clamped)
        return np.array([ya[0], yb[1 - self._iq] - self.phi, yb[2], yb[3], h, c])

    def _bc_jac(self, ya, yb, p):
        obs, g = self._obs_z(ya, yb, p)
        _, dh = self.end_condition("right", obs, g)
        _, dc = self.control_equation(obs, g)
        e = np.eye(11)
        rows = np.vstack([e[0], e[5 - self._iq], e[6], e[7], dh, dc])
        return rows[:, :4], rows[:, 4:8], rows[:, 8:]

    def _select_jac(self):
        Ja, Jb, Jp = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 3))
        Jb[0, self._iq] = 1.0
        Jp[1:, :] = np.eye(3)
        return Ja, Jb, Jp
