"""The full arch, s in [-1, 1], loaded at s_e = e/L (off-centre when e != 0).

The load point splits the rod into a right segment (length 1 - s_e) and a
left one (length 1 + s_e). Each is shot from its own end to the load point
in its own frame; the left frame is the mirror image (x -> -x), so that both
ends have "outward" as +x, the same ODE and the same support conditions.
In the mirrored frame the tangent angle is -theta and the curvature the same.

Unknowns ``u = (q_R, fx_R, fy_R, q_L, fx_L, fy_L, x_p, lam)``: each end's free
parameter and substrate force, the load point's abscissa, and the control.
Seven equations:

    theta_R(s_e) + theta_L(s_e) = 0        tangent continuity (mirrored angles)
    kappa_R(s_e) - kappa_L(s_e) = 0        no point moment at the indenter
    z_R(s_e) - z_L(s_e) = 0                both ends on the substrate y = 0
    control                                 dy - lam (or P - lam), P = fy_R + fy_L
    right end condition, left end condition (supports.py)
    indenter: held  x_p - x_p0 = 0          (the paper's displaced node)
              free  fx_R - fx_L = 0         (no horizontal reaction, Q = 0)

Q = fx_L - fx_R is the indenter's horizontal force on the rod (positive to +x).

Multiple shooting (``pieces`` > 1): at large forces each end's loaded rod is cut
into ``pieces`` equal pieces, shot one by one from the end. The state (theta,
kappa) at each cut joins the unknowns, before lam: the right end's cuts from
its end inward, then the left end's; and each cut adds two matching equations,
theta and kappa of the piece arriving there minus the cut's. Positions add up
piece by piece. ``with_pieces`` moves a state between cuttings.

An end in ``rolling_ends`` rolls on the substrate as on the half arch
(half_arch.py): its q is then the loaded segment's length, from the load point
to the contact, where theta = pi in the end's frame, and its dx is that of the
anchor, the contact's abscissa plus the rolled-off length. An end in
``pressed_ends`` is a hinge pressed on the substrate (half_arch.py): held at
theta = pi in its frame, its q is the end's curvature; one in ``lying_ends`` has
the rod beside the hinge lying flat on the substrate, and its q is the loaded
segment's length to where it leaves the substrate (kappa = 0 there).

An end in mode ``lifted`` has left the substrate (``lift_off``; held indenter
only, see ``can_lift``). It carries no force, so its rod is the stress-free
arc, turned with the load point's tangent; its q is still the tip's angle. The
substrate equation z_R = z_L gives way to f_y = 0 there, and the support's
condition to f_x = 0; dy is measured from the other end, the one on the
substrate, and ``lift_<end>`` is the lifted tip's height, which returns to 0
where it touches down.
"""
from __future__ import annotations

import numpy as np

from . import ode
from .arch import (ArchModel, Segment, along_substrate, lying_substrate_gap, recast,
                   rolled_substrate_gap, smallest, substrate_gap, with_dips)
from .self_gap import FLAT, TOUCH_DEPTH, Arm, arms_gap, flat_gap
from .supports import holds_nothing_sideways

ENDS = ("left", "right")
# Multiple shooting: where a piece of rod amplifies a change of its start state more
# than this, the pieces double (up to MAX_PIECES per end). At large forces a shot's
# sensitivity grows as exp(sqrt|f| length): Newton's basin shrinks with it, and the
# closed form's difference quotients lose their digits (pendulum.py) around 1e6.
# Halving the pieces' length takes the square root of the amplification.
PIECE_AMPLIFICATION = 1e3
MAX_PIECES = 32
# Once the rod is in pieces, the forces' working scales follow |f| (a quarter of the
# largest, renewed each time that doubles or halves; the natural ones again in one
# piece): steps fixed in scaled arclength would otherwise gain ~1 in P each on a push
# toward P ~ 1e3, and on the way back steps sized for P ~ 1e3 would be too coarse for
# the events of small loads. Newton's test of the residual keeps its own scales, so
# the accuracy asked for is the same.
FORCE_SCALE_FRACTION = 0.25
# A path on a symmetric branch (``symmetry_rows``): the state mirror-symmetric to
# this (scaled; a sway's amplitude is larger wherever its tangent is not mostly
# antisymmetric), its direction's antisymmetric part below this (a sway's is O(1)
# near its branch point)
SYMMETRIC_STATE = 1e-5
SYMMETRIC_TANGENT = 1e-3


class FullArch(ArchModel):
    ends = ENDS
    symmetric = False
    rolling_ends = frozenset()
    pressed_ends = frozenset()
    lying_ends = frozenset()          # a subset of pressed_ends
    spring_tails = frozenset()        # rolled spring ends, a subset of rolling_ends
    substrate_contacts = frozenset()  # ends whose rod is held on the substrate (rod_on_substrate.py)
    # A symmetric scene under a free indenter, both ends slipping alike from a
    # mirror-symmetric state: nothing fixes the arch's sideways slide (its Jacobian
    # has that null direction), and symmetry fixes it, as the half arch's does. The
    # friction rules set the load point's abscissa held there (``gauged``). A
    # ``loose`` arch is held at x_p0, or where the chain hands it back (handoff.py).
    slide_gauge = None
    pieces = 1                        # shots per end: > 1 is multiple shooting
    force_scale = 0.0                 # the forces' working scale, if above f and fh

    def __init__(self, phi, supports: dict, control, tol, s_e=0.0, indenter="held",
                 modes=None, dx_stick=None):
        super().__init__(phi, supports, control, tol, modes, dx_stick)
        if not -1.0 < s_e < 1.0:
            raise ValueError(f"the load point s_e = {s_e!r} must lie inside the arch, (-1, 1)")
        self.s_e, self.indenter = s_e, indenter
        self.seg = {"right": Segment(phi, 1.0 - s_e, supports["right"]),
                    "left": Segment(phi, 1.0 + s_e, supports["left"])}
        self.x_p0 = np.sin(phi * s_e) / phi
        self.z_p0 = (np.cos(phi * s_e) - np.cos(phi)) / phi
        self._rescale()

    @property
    def method_used(self) -> str:
        return "multiple shooting" if self.pieces > 1 else self.method

    def _rescale(self):
        f, fh, a, ang = self.f, self.fh, self.a, self.ang
        mids = [ang, 1.0] * (2 * (self.pieces - 1))     # (theta, kappa) at each cut
        fw, fhw = max(f, self.force_scale), max(fh, self.force_scale)   # working scales
        self.scale = np.array([ang, fhw, fw, ang, fhw, fw, a] + mids + [self.lam_scale])
        self.residual_scale = np.array([
            ang, 1.0, fw if self.lifted_end else a, self.lam_scale, self.horizontal_scale("right"),
            self.horizontal_scale("left"), self.indenter_scale]
            + mids)

    def undeformed(self):
        # the stress-free arc at a cut a distance d from its end: theta = phi (1 - d)
        cuts = [v for end in ("right", "left") for j in range(1, self.pieces)
                for v in (self.phi * (1.0 - self.seg[end].length * j / self.pieces), self.phi)]
        return np.array([self.seg["right"].end_param0(), 0.0, 0.0,
                         self.seg["left"].end_param0(), 0.0, 0.0, self.x_p0, *cuts, 0.0])

    @classmethod
    def from_half(cls, half, u_half):
        """The full-arch model and unknowns of a symmetric half-arch state."""
        sup = half.supports["right"]
        full = cls(half.phi, {"left": sup, "right": sup}, half.control, half.tol, 0.0,
                   half.indenter, modes={e: half.modes["right"] for e in ENDS},
                   dx_stick={e: half.dx_stick["right"] for e in ENDS})
        full.shots, full.shot_counts = half.shots, half.shot_counts
        full.pieces = 1                 # the half arch's one shot per end
        full._rescale()
        if getattr(half, "rolling", False):
            full.rolling_ends = frozenset(ENDS)
        if getattr(half, "pressed", False):
            full.seg = {e: along_substrate(full.phi, full.seg[e].length, sup) for e in ENDS}
            full.pressed_ends = frozenset(ENDS)
        if getattr(half, "lying", False):
            full.lying_ends = frozenset(ENDS)
        q = np.asarray(u_half[:3], dtype=float)
        return full, np.concatenate([q, q, [0.0, u_half[3]]])

    def to_half(self, u, t, eps):
        """The half-arch model, unknowns and (scaled) tangent of a state u, tangent
        t (None: no tangent, only the state), of a plain full arch,
        mirror-symmetric to eps (scaled): the way back
        from ``from_half``, taken where a sway rejoins the symmetric branch; the
        right end's unknowns stand for both. None for a geometry the half arch
        has no form for (multiple shooting, rolled spring tails, held rods and
        tips, collocation) or a state that is not symmetric."""
        if type(self) is not FullArch or not self.symmetric_scene or self.pieces != 1 \
                or self.force_scale \
                or self.spring_tails or self.substrate_contacts \
                or not self.is_mirror_symmetric(u, eps) \
                or abs(self.dx_stick["left"] - self.dx_stick["right"]) > self.tol * self.a:
            return None
        from .half_arch import HalfArch
        half = HalfArch(self.phi, self.supports["right"], self.control, self.tol,
                        self.modes["right"], self.dx_stick["right"], self.indenter)
        half.shots, half.shot_counts = self.shots, self.shot_counts
        half.rolling = bool(self.rolling_ends)
        if self.pressed_ends:
            half.pressed = True
            half.seg = along_substrate(self.phi, 1.0, half.support)
        half.lying = bool(self.lying_ends)
        keep = [0, 1, 2, len(u) - 1]           # the right end's unknowns and the control
        uh = np.asarray(u, dtype=float)[keep]
        if t is None:
            return half, uh, None
        th = np.asarray(t, dtype=float)[keep] * self.scale[keep] / half.scale
        return half, uh, th / np.linalg.norm(th)

    @staticmethod
    def antisymmetric_tangent(v):
        """Full-arch direction of a half-arch antisymmetric mode (dq, dfx, dfy, dx_p)."""
        return np.array([v[0], v[1], v[2], -v[0], -v[1], -v[2], v[3], 0.0])

    @property
    def gauged(self) -> bool:
        """Whether the indenter's equation Q = 0 gives way to the load point held at
        ``slide_gauge``: both ends slipping alike under a free indenter, entered from
        a symmetric scene's mirror-symmetric state (``slide_gauge`` set there). The
        two friction forces then balance by symmetry (Q = 0 is the symmetric state's
        own), and the one equation that fixed nothing (the slide) is replaced by one
        that fixes it. Also where nothing holds the arch sideways at all (``loose``),
        held where it started."""
        m = self.modes
        return self.loose or (
            self.slide_gauge is not None and self.indenter == "free"
            and m["left"] == m["right"] and m["left"] in ("slip_out", "slip_in")
            and not self.substrate_contacts and self.lifted_end is None)

    @property
    def loose(self) -> bool:
        """Whether nothing holds the arch sideways: a free indenter and both ends
        with f_x = 0 (frictionless, or on springs of k = 0). Its sideways slide is
        then a rigid motion that changes no force: the load point is held where it
        started (``x_p0``), and Q = 0 follows from the ends' f_x = 0 and the
        arch's horizontal balance, so no equation is lost and the sway's
        singularity is the free indenter's own."""
        return self.indenter == "free" and all(
            holds_nothing_sideways(self.supports[e]) for e in ENDS)

    @property
    def indenter_scale(self) -> float:
        """The indenter's row's natural size (``indenter_equation``): a length
        where it holds the load point (held, gauged), a force where Q = 0."""
        return self.a if self.indenter == "held" or self.gauged else self.fh

    def indenter_equation(self, obs, g):
        """The indenter's row: held, x_p at its start; free, Q = 0; gauged, x_p at
        the slide's gauge."""
        if self.indenter == "held":
            return obs["x_p"] - self.x_p0, g["x_p"]
        if self.gauged:
            at = self.x_p0 if self.slide_gauge is None else self.slide_gauge
            return obs["x_p"] - at, g["x_p"]
        return -obs["Q"], -g["Q"]

    @property
    def symmetric_scene(self) -> bool:
        return self.s_e == 0.0 and self.supports["left"] == self.supports["right"]

    @property
    def mirror_alike(self) -> bool:
        """Whether the ends are mirror images of each other in their present
        modes: a symmetric scene, or a centred load on a plain full arch whose two
        moment-free ends are both held in place at mirrored anchors (a hinge and a
        stuck friction end, or two stuck friction ends of unlike mu). A stuck
        friction end is a hinge until it slips or lifts, each its own event: a
        158.5 deg arch, hinged and on friction (free indenter), sways and returns
        to its branch point there, and without this its return's fold, 1e-12 in dy
        from the branch point, was taken for a snap at tol 1e-9."""
        if self.symmetric_scene:
            return True
        kinds = {self.supports[e].kind for e in ENDS}
        return (self.s_e == 0.0 and kinds <= {"pinned", "friction"}
                and all(self.modes[e] == "stuck" for e in ENDS)
                and not (self.rolling_ends or self.pressed_ends or self.spring_tails
                         or self.substrate_contacts)
                and abs(self.dx_stick["left"] - self.dx_stick["right"]) <= self.tol * self.a)

    def _kernel2(self, u):
        """The two-dimensional kernel of the scaled Jacobian at a branch point (rows)."""
        _, J = self.residual_jacobian(u)
        return np.linalg.svd(J * self.scale / self.residual_scale[:, None])[2][-2:]

    def _symmetric_part_free(self, K):
        """The combination of the kernel rows K (scaled) with no antisymmetric part
        (unit), the parts taken unscaled."""
        A = np.array([self._antisymmetric(k) for k in K * self.scale])
        v = np.linalg.svd(A)[0][:, -1] @ K
        return v / np.linalg.norm(v)

    def _cut_slices(self):
        """Where u holds the right and the left end's cuts (empty for one piece)."""
        c = 2 * (self.pieces - 1)
        return slice(7, 7 + c), slice(7 + c, 7 + 2 * c)

    @staticmethod
    def _paired_slices(ends, width: int):
        """Where u holds two ends' own extra unknowns, ``width`` each from index 7
        (a geometry's, the right end's first), which mirror each other on a
        symmetric state; empty slices unless both ends have them."""
        if len(ends) == 2:
            return slice(7, 7 + width), slice(7 + width, 7 + 2 * width)
        return slice(7, 7), slice(7, 7)

    def _extra_scales(self, ends, scales, residual_scales):
        """The scales with each of ``ends``' extra unknowns (``scales`` each) before
        the control, and their equations' (``residual_scales`` each) at the end."""
        n = len(ends)
        self.scale = np.concatenate([self.scale[:-1], list(scales) * n, self.scale[-1:]])
        self.residual_scale = np.concatenate([self.residual_scale, list(residual_scales) * n])

    def _antisymmetric(self, w):
        """The antisymmetric part of a vector w, scaled or not: the ends' (and their
        cuts') differences and the load point's abscissa (both ends share their
        scales)."""
        w = np.asarray(w, dtype=float)
        r, l = self._cut_slices()
        return np.concatenate([w[0:3] - w[3:6], [w[6]], w[r] - w[l]])

    def is_mirror_symmetric(self, u, eps: float) -> bool:
        """Whether u is a symmetric state of a symmetric scene, to eps (scaled)."""
        if not self.mirror_alike or self.modes["left"] != self.modes["right"] \
                or len(self.rolling_ends) == 1 or len(self.pressed_ends) == 1 \
                or len(self.lying_ends) == 1:
            return False
        return bool(np.max(np.abs(self._antisymmetric(np.asarray(u) / self.scale))) <= eps)

    def symmetry_rows(self, u, t):
        """Where the path follows a symmetric branch (u mirror-symmetric to
        SYMMETRIC_STATE, its direction t's antisymmetric part below
        SYMMETRIC_TANGENT): the rows R (scaled) whose null space is the symmetric
        states, for Newton and the tangent to hold R w = 0 (``continuation``),
        and ``symmetrized`` to put them there exactly; None elsewhere. On the
        full arch the symmetric branch's J is singular at each sidesway point,
        and near one Newton's step along the sway mode is the shots' noise
        amplified ~1/distance: at tol 1e-9 it failed within 1e-5 of a 148.0 deg
        release's branch point, which was located only to that zone. Within the
        symmetric states the system is regular there (the singular direction is
        antisymmetric). Shooting models only."""
        if self.method != "shooting" or t is None or len(u) != len(self.scale) \
                or self.antisymmetric_part(t) > SYMMETRIC_TANGENT \
                or not self.is_mirror_symmetric(u, SYMMETRIC_STATE):
            return None
        return self._antisymmetric(np.eye(len(u)))

    def symmetrized(self, w):
        """The scaled vector w on the symmetric states exactly (R w = 0 for
        ``symmetry_rows``' R): each mirrored pair its mean, the load point's
        abscissa zero. Exact in floating point, as the half arch's states are:
        Newton's least-squares step leaves R w at round-off."""
        w = np.array(w, dtype=float)
        r, l = self._cut_slices()
        for a, b in ((slice(0, 3), slice(3, 6)), (r, l)):
            w[a] = w[b] = 0.5 * (w[a] + w[b])
        w[6] = 0.0
        return w

    def antisymmetric_part(self, t) -> float:
        """Size of the antisymmetric part of a scaled direction t: 0 along a
        symmetric branch, O(1) along a sidesway mode."""
        return float(np.linalg.norm(self._antisymmetric(t)) / np.linalg.norm(t))

    def neck_parts(self, u, t):
        """On a symmetric branch (``symmetry_rows``' test) of a plain full arch: the
        half arch's (problem, state, tangent), its symmetric block, whose
        det [J; t] the continuation's neck guard reads too
        (``continuation.neck_dets``). There the full arch's own det [J; t] is
        that block's times the antisymmetric one's, and a step that jumps across
        a neck onto a branch past a sway flips both: a 120.0 deg friction arch
        (mu = 0.230, held) stepped from its slipping branch before the knee of
        its P maximum onto a stiffer branch, which comes from ends slid far
        inwards, unseen at every tol, where the half arch halved its step.
        Elsewhere none."""
        if t is None or self.antisymmetric_part(t) > SYMMETRIC_TANGENT:
            return ()
        half = self.to_half(u, t, SYMMETRIC_STATE)
        return () if half is None else (half,)

    def state_det(self, u) -> float:
        """det of the scaled Jacobian at fixed control (every column but the
        control's). On a symmetric branch its symmetric and antisymmetric blocks
        part, and it changes sign at each sidesway branch point, as the half
        arch's antisymmetric determinant does (and at a fold of the control,
        which no branch point near it has)."""
        _, J = self.residual_jacobian(u)
        sign, logdet = np.linalg.slogdet((J * self.scale / self.residual_scale[:, None])[:, :-1])
        return float(sign * np.exp(logdet))

    def symmetric_mode(self, u):
        """At a sidesway branch point: the symmetric branch's direction (scaled, unit)."""
        return self._symmetric_part_free(self._kernel2(u))

    def control_free_mode(self, u):
        """At a branch point: the kernel direction of J that leaves the control
        fixed (scaled, unit), or None where the whole kernel does."""
        K = self._kernel2(u)
        c = K[:, -1]
        if np.max(np.abs(c)) < 1e-12:
            return None
        s = K[1] * c[0] - K[0] * c[1]
        return s / np.linalg.norm(s)

    def bifurcation_mode(self, u, t_before):
        """At a branch point: the kernel direction of J that is not the branch
        we came on (scaled, unit), and its symmetry.

        For a symmetric scene the kernel splits into a symmetric and an
        antisymmetric part about the load point: the mode is the antisymmetric
        combination. Otherwise it is the kernel direction orthogonal to the
        tangent just before the point, ``t_before`` (the tangent at the point
        itself is ill-defined, the kernel being two-dimensional there).
        """
        K = self._kernel2(u)
        if self.mirror_alike:
            Ku = K * self.scale                   # unscaled, to compare the two ends
            r, l = self._cut_slices()                              # symmetric parts
            S = np.hstack([Ku[:, 0:3] + Ku[:, 3:6], Ku[:, r] + Ku[:, l], Ku[:, -1:]])
            U, sv, _ = np.linalg.svd(S)          # a @ S = 0: the combination with no
            v = U[:, -1] @ K                      # symmetric part
            sym = "antisymmetric" if sv[-1] < 1e-6 * sv[0] else "symmetric"
            if sym == "symmetric":   # the antisymmetric part vanishes instead
                v = self._symmetric_part_free(K)
        else:
            v = max(K, key=lambda r: np.linalg.norm(r - (r @ t_before) * t_before))
            v = v - (v @ t_before) * t_before
            sym = "none"
        return v / np.linalg.norm(v), sym

    # -- a lifted end -------------------------------------------------------------------
    @property
    def lifted_end(self):
        """The end off the substrate, or None."""
        return next((e for e in ENDS if self.modes.get(e) == "lifted"), None)

    def can_lift(self, end) -> bool:
        """Whether the end can leave the substrate and the path go on, on one foot.

        Only under a held indenter: it holds the load point in x, so the arch on
        one foot keeps its balance. A free indenter pushes down only, and an arch
        on one foot would tip over it: no quasi-static path goes on there. Where
        nothing holds the arch sideways (``loose``) the held indenter's Q is zero
        too, and the two are one problem, up to the slide: the path goes on. Only a
        unilateral end whose tip stands on the substrate (no rolling contact),
        while the other end is down. A lifted spring end's tip is still pulled by
        its spring (``supports.Support.condition``): its rod carries (f_x, 0)."""
        return ((self.indenter == "held" or self.loose) and self.lifted_end is None
                and self.supports[end].kind in ("friction", "frictionless", "spring")
                and end not in self.rolling_ends and self.seg[end].free == "theta")

    # why an end that reaches f_y = 0 is not followed off the substrate (see
    # ``why_not_lift``); the collocation model holds both feet down and says so
    _NO_LIFT = "The model does not follow an end in rolling contact off the substrate."

    def why_not_lift(self, end):
        """None where the end can lift and the path go on (``can_lift``), else why not,
        as a sentence for the run's message."""
        if self.can_lift(end):
            return None
        if self.indenter == "free":
            return ("On its other foot the arch would tip over the free indenter, which "
                    "holds nothing sideways: no quasi-static path goes on.")
        return self._NO_LIFT

    def switch_lifted(self, u, end):
        """The same state with this end lifted, or set down again where its tip is
        (stuck there, or free if frictionless)."""
        if self.modes[end] != "lifted":
            return self.with_modes({end: "lifted"}), np.array(u, dtype=float)
        mode = self.supports[end].initial_mode()
        return (self.with_modes({end: mode}, {end: self.observe(u)[f"dx_{end}"]}),
                np.array(u, dtype=float))

    # -- rolling ends ------------------------------------------------------------------
    @property
    def rolling(self) -> bool:
        return bool(self.rolling_ends)

    def can_roll(self, end) -> bool:
        """As on the half arch: moment-free unilateral ends, shot (not collocated). A
        spring end rolls with its tail pulled by the spring (spring_tail.py)."""
        return (self.supports[end].kind in ("friction", "frictionless", "spring")
                and self.modes[end] != "lifted"
                and self.seg[end].free == "theta" and self.method == "shooting")

    # -- pressed hinges (half_arch.py) ------------------------------------------------
    def can_press(self, end) -> bool:
        return (self.supports[end].kind == "pinned" and self.seg[end].free == "theta"
                and self.method == "shooting")

    def press_margin(self, u, end) -> float:
        return self.phi - float(u[0 if end == "right" else 3])

    def switch_pressed(self, u, end):
        """The same state with this end pressed (kappa_end free) or released (a hinge)."""
        new = self.with_modes()
        k = 0 if end == "right" else 3
        v = np.array(u, dtype=float)
        new.seg = dict(self.seg)
        if end in self.pressed_ends:
            new.pressed_ends = self.pressed_ends - {end}
            new.seg[end] = Segment(self.phi, self.seg[end].length, self.supports[end])
            v[k] = np.pi
        else:
            new.pressed_ends = self.pressed_ends | {end}
            new.seg[end] = along_substrate(self.phi, self.seg[end].length, self.supports[end])
            v[k] = self.phi
        return new, v

    def lie_margin(self, u, end) -> float:
        return self.seg[end].length - float(u[0 if end == "right" else 3])

    def switch_lying(self, u, end):
        """Pressed (kappa_end = 0) <-> lying (the loaded segment its full length)."""
        new = self.with_modes()
        k = 0 if end == "right" else 3
        v = np.array(u, dtype=float)
        if end in self.lying_ends:
            new.lying_ends = self.lying_ends - {end}
            v[k] = 0.0
        else:
            new.lying_ends = self.lying_ends | {end}
            v[k] = self.seg[end].length
        return new, v

    def _anchored(self, end) -> bool:
        """The end's dx is the anchor's: the contact plus the rod beyond it. Not a
        rolled spring end's: the spring holds its tip, and the contact slides on
        the frictionless substrate (spring_tail.py)."""
        return ((end in self.rolling_ends and end not in self.spring_tails)
                or end in self.lying_ends)

    def unroll_margin(self, u, end) -> float:
        return self.seg[end].length - float(u[0 if end == "right" else 3])

    def switch_rolling(self, u, end):
        """The same state with this end switched between tip and rolling contact."""
        if self.supports[end].kind == "spring":     # its tail is loaded by the spring
            from .spring_tail import FullArchSpringTail
            return FullArchSpringTail.rolled(self, u, end)
        new = self.with_modes()
        k = 0 if end == "right" else 3
        v = np.array(u, dtype=float)
        if end in self.rolling_ends:
            new.rolling_ends = self.rolling_ends - {end}
            v[k] = np.pi
        else:
            new.rolling_ends = self.rolling_ends | {end}
            v[k] = self.seg[end].length
        return new, v

    def _segment_for(self, end, u):
        k = 0 if end == "right" else 3
        seg = self.seg[end]
        if end in self.lying_ends:
            return (along_substrate(self.phi, float(u[k]), seg.support),
                    np.array([0.0, u[k + 1], u[k + 2]]))
        if end not in self.rolling_ends:
            return seg, u[k:k + 3]
        return Segment(self.phi, float(u[k]), seg.support), np.array([np.pi, u[k + 1], u[k + 2]])

    # -- multiple shooting -------------------------------------------------------------
    def _cut(self, end, j) -> int:
        """Index in u of theta at the end's j-th cut (j = 1 .. pieces - 1, from the end);
        kappa follows it."""
        return 7 + 2 * (self.pieces - 1) * (0 if end == "right" else 1) + 2 * (j - 1)

    def _rod_pieces(self, end, u):
        """The end's loaded rod as ``pieces`` equal pieces, from the end to the load
        point: [(segment, q)]. The first starts from the end as the whole segment
        would; each other one from the state (theta, kappa) at its cut, which the
        unknowns hold, under the same force."""
        seg, q = self._segment_for(end, u)
        n = self.pieces
        if n == 1:
            return [(seg, np.asarray(q, dtype=float))]
        ln = seg.length / n
        out = [(Segment(self.phi, ln, seg.support, seg.free, seg.theta_end),
                np.asarray(q, dtype=float))]
        for j in range(1, n):
            i = self._cut(end, j)
            out.append((Segment(self.phi, ln, seg.support, "kappa", float(u[i])),
                        np.array([u[i + 1], q[1], q[2]], dtype=float)))
        return out

    def _end_shot(self, end, u, rtol, method):
        """The end's loaded rod shot piece by piece: the state at the load point
        relative to the end (or contact), its derivative in all of u (4, n), the
        matching conditions at the cuts [(value, gradient)], and the largest
        amplification of a piece (max |d y / d start|).

        A piece from a cut has theta and kappa there as its start. Its shot gives
        the kappa column; the theta column follows from the elastica's invariance
        under a rotation (theta -> theta + a with the force turned by -a, so the
        shape turns by a): d/dtheta0 = (1, 0, z, -x) + (-f_y d/df_x + f_x d/df_y).
        Where the loaded length is the end's unknown (a rolling or lying end), each
        piece is 1/pieces of it and its end state moves along the flow: -rhs/pieces.
        """
        k = 0 if end == "right" else 3
        pieces = self._rod_pieces(end, u)
        n, N = len(pieces), len(u)
        anchored = self._anchored(end)
        pos, dpos = np.zeros(2), np.zeros((2, N))
        matches, amp = [], 0.0
        for j, (seg, q) in enumerate(pieces):
            shot = self._shoot(seg, q, rtol, method)
            y, d = shot.y0, shot.dy0
            amp = max(amp, float(np.max(np.abs(d[:, 0]))))
            G = np.zeros((4, N))
            G[:, k + 1], G[:, k + 2] = d[:, 1], d[:, 2]
            if j == 0:
                G[:, k] = -ode.rhs(0.0, y, q[1], q[2]) / n if anchored else d[:, 0]
            else:
                i = self._cut(end, j)
                G[:, i] = np.array([1.0, 0.0, y[3], -y[2]]) - q[2] * d[:, 1] + q[1] * d[:, 2]
                G[:, i + 1] = d[:, 0]
                if anchored:
                    G[:, k] = -ode.rhs(0.0, y, q[1], q[2]) / n
            if j < n - 1:
                i = self._cut(end, j + 1)
                for row in (0, 1):
                    g = G[row].copy()
                    g[i + row] -= 1.0
                    matches.append((y[row] - u[i + row], g))
            pos, dpos = pos + y[2:4], dpos + G[2:4]
        return (np.concatenate([y[:2], pos]), np.vstack([G[:2], dpos]), matches,
                amp if method != "verify" else np.nan)

    def for_large_forces(self, u):
        """The model to go on with at u where the forces have grown or fallen, or
        None: twice the pieces where a piece amplifies more than PIECE_AMPLIFICATION
        (up to MAX_PIECES), half where a piece of twice the length would amplify
        less than a thirtieth of it (about the square: the way back, with a margin);
        and the forces' working scales renewed where |f| has left them by a factor
        2 (FORCE_SCALE_FRACTION), back to the natural ones in one piece. Returns
        (model, u, whether the pieces changed)."""
        amp = self.observe(u).get("amplification", 0.0)
        pieces = self.pieces
        if pieces * 2 <= MAX_PIECES and amp > PIECE_AMPLIFICATION:
            pieces *= 2
        elif pieces > 1 and amp * amp < PIECE_AMPLIFICATION / 30:
            pieces //= 2
        big = FORCE_SCALE_FRACTION * float(np.max(np.abs(np.asarray(u)[[1, 2, 4, 5]])))
        target = big if pieces > 1 and big > self.f else 0.0
        now = max(self.f, self.force_scale)
        rescale = (target != self.force_scale
                   and (target == 0.0 or not 0.5 * now <= max(self.f, target) <= 2 * now))
        if pieces == self.pieces and not rescale:
            return None
        new, v = self.with_pieces(u, pieces) if pieces != self.pieces else (self, u)
        if rescale:
            new = recast(new, type(new), force_scale=target)
        return new, np.array(v, dtype=float), pieces != self.pieces

    def with_pieces(self, u, n: int):
        """The same state under n pieces per end (multiple shooting): the model and
        its unknowns. The cuts' states come from shooting each new piece's start
        from the nearest old cut before it, so no shot is longer than an old piece."""
        new = recast(self, type(self), pieces=int(n))
        old = {end: self._rod_pieces(end, u) for end in ENDS}
        mids = []
        for end in ("right", "left"):         # the order of the unknowns
            total = old[end][0][0].length * self.pieces
            for j in range(1, n):
                at = total * j / n                         # from the end
                m = min(int(at / (total / self.pieces) + 1e-12), self.pieces - 1)
                seg, q = old[end][m]
                rest = at - m * seg.length
                if rest <= 1e-14 * total:      # the old piece's own start
                    th, ka = ode._end_state(self.phi, [q[0]], seg.free, seg.theta_end)[:2]
                else:
                    piece = Segment(self.phi, rest, seg.support, seg.free, seg.theta_end)
                    th, ka = piece.shoot(q, self.rtol, self.shots).y0[:2]
                mids += [th, ka]
        v = np.concatenate([np.asarray(u[:7], dtype=float), mids, [float(u[-1])]])
        return new, v

    def _rolled_off(self, end, u):
        """The anchor's shift from the contact: the rolled-off (or lying) length."""
        if not self._anchored(end):
            return 0.0
        k = 0 if end == "right" else 3
        return float(u[k]) - self.seg[end].length

    def _evaluate(self, u, rtol, method=None):
        R, dR, match_R, amp_R = self._end_shot("right", u, rtol, method)
        L, dL, match_L, amp_L = self._end_shot("left", u, rtol, method)
        x_p = u[6]
        obs = {"theta_R0": R[0], "theta_L0": L[0], "kappa_R0": R[1],
               "kappa_L0": L[1], "z_R": R[3], "z_L": L[3],
               "fx_right": u[1], "fy_right": u[2], "fx_left": u[4], "fy_left": u[5],
               "dx_right": x_p - R[2] - self.x0 + self._rolled_off("right", u),
               "dx_left": -(x_p + L[2]) - self.x0 + self._rolled_off("left", u),
               "dy": self.z_p0 - R[3], "P": u[2] + u[5], "lam": u[-1], "x_p": x_p,
               "lift_right": 0.0, "lift_left": 0.0,
               "Q": u[4] - u[1], "amplification": max(amp_R, amp_L)}
        for end, k in (("right", 0), ("left", 3)):
            free_theta = self.seg[end].free == "theta"
            obs[f"theta_end_{end}"] = u[k] if free_theta else self.seg[end].theta_end
            obs[f"kappa_end_{end}"] = self.phi if free_theta else u[k]
            if self._anchored(end):
                obs[f"theta_end_{end}"] = np.pi
                obs[f"s_contact_{end}"] = u[k]
            if end in self.lying_ends:
                obs[f"kappa_end_{end}"] = 0.0
        e = np.eye(len(u))
        g = {"theta_R0": dR[0], "theta_L0": dL[0], "kappa_R0": dR[1],
             "kappa_L0": dL[1], "z_R": dR[3], "z_L": dL[3],
             "fx_right": e[1], "fy_right": e[2], "fx_left": e[4], "fy_left": e[5],
             "dx_right": e[6] - dR[2] + (e[0] if self._anchored("right") else 0.0),
             "dx_left": -e[6] - dL[2] + (e[3] if self._anchored("left") else 0.0),
             "dy": -dR[3],
             "P": e[2] + e[5], "lam": e[-1], "x_p": e[6], "Q": e[4] - e[1]}
        up = self.lifted_end
        if up is not None:      # the load point's height is the standing end's measure
            (zu, gu), (zd, gd) = (((R[3], dR[3]), (L[3], dL[3])) if up == "right"
                                  else ((L[3], dL[3]), (R[3], dR[3])))
            obs["dy"], g["dy"] = self.z_p0 - zd, -gd
            obs[f"lift_{up}"], g[f"lift_{up}"] = zd - zu, gd - gu
        for i, (value, grad) in enumerate(match_R + match_L):   # the cuts' matching
            obs[f"cut_{i}"], g[f"cut_{i}"] = value, grad
        return obs, g

    def _equations(self, obs, g):
        ind = self.indenter_equation(obs, g)
        up = self.lifted_end
        # both ends on the substrate; or the lifted one carries no vertical force
        ground = ((obs["z_R"] - obs["z_L"], g["z_R"] - g["z_L"]) if up is None
                  else (obs[f"fy_{up}"], g[f"fy_{up}"]))
        return [(obs["theta_R0"] + obs["theta_L0"], g["theta_R0"] + g["theta_L0"]),
                (obs["kappa_R0"] - obs["kappa_L0"], g["kappa_R0"] - g["kappa_L0"]),
                ground,
                self.control_equation(obs, g),
                self.end_condition("right", obs, g), self.end_condition("left", obs, g), ind
                ] + [(obs[f"cut_{i}"], g[f"cut_{i}"]) for i in range(4 * (self.pieces - 1))]

    # -- shapes and contact -------------------------------------------------------------
    def _loaded_shape(self, end, u, rtol, n):
        """s, theta, kappa, x, z of the end's loaded rod, s from the load point, x and
        z from the end (or contact): its pieces' shapes joined at the cuts."""
        pieces = self._rod_pieces(end, u)
        if len(pieces) == 1:
            seg, q = pieces[0]
            return seg.shape(q, rtol, n, self.shots)
        m = 2 * max(5, n // (2 * len(pieces))) + 1    # odd: an even count of intervals in all
        parts, off = [], np.zeros(2)
        for j, (seg, q) in enumerate(pieces):     # from the end to the load point
            s, th, ka, x, z = seg.shape(q, rtol, m, self.shots)
            s0 = (len(pieces) - 1 - j) * seg.length          # the piece's load-side s
            parts.append((s + s0, th, ka, x + off[0], z + off[1]))
            off = off + (x[0], z[0])
        # from the load point out; each cut once (the nearer piece's last sample goes)
        parts = parts[::-1]
        out = [np.concatenate([p[c][:None if i == len(parts) - 1 else -1]
                               for i, p in enumerate(parts)]) for c in range(5)]
        return tuple(out)

    def _segments(self, u, n, rtol=None):
        """(s, theta, x, y) of each segment in substrate coordinates, from the load point."""
        obs = self.observe(u)
        rtol = rtol or max(self.rtol, 1e-10)
        out = {}
        for end, sign in (("right", 1.0), ("left", -1.0)):
            s, th, x, z = self._arm(end, u, n, rtol, obs)
            out[end] = (s, th, sign * x, z)
        return out

    def _arm(self, end, u, n, rtol, obs):
        """(s, theta, x, z) of one arm from the load point to its tip, x in the end's
        frame from the centre."""
        s, th, ka, x, z = self._loaded_shape(end, u, rtol, n)
        # the end's (or contact's) abscissa in the end's frame
        x_end = self.x0 + obs[f"dx_{end}"] - self._rolled_off(end, u)
        if self._anchored(end):     # the force-free tail curls up, or the rod lies flat
            tail = ode.lying_tail if end in self.lying_ends else ode.rolled_tail
            sig, tht, xt, zt = tail(self.phi, self.seg[end].length - s[-1], n)
            s, th = np.concatenate([s, s[-1] + sig]), np.concatenate([th, tht])
            x, z = np.concatenate([x, xt]), np.concatenate([z, zt])
        return s, th, x_end + x, z + obs[f"lift_{end}"]

    def energy(self, u, n: int = 401) -> float:
        """Bending energy, the sum over both segments of int (kappa - phi)^2 / 2 ds."""
        rtol = max(self.rtol, 1e-12)
        return float(sum(self._arm_energy(end, u, n, rtol) for end in ("right", "left")))

    def _arm_energy(self, end, u, n, rtol) -> float:
        """One arm's bending energy: its loaded rod's (a rolling end's tail is
        stress-free), and a lying rod's flat stretch (kappa = 0)."""
        from .half_arch import _simpson
        s, th, ka, x, z = self._loaded_shape(end, u, rtol, n)
        e = 0.5 * _simpson((ka - self.phi) ** 2, s)
        if end in self.lying_ends:
            e += 0.5 * self.phi ** 2 * (self.seg[end].length - s[-1])
        return e

    def shape(self, u, n: int = 101):
        seg = self._segments(u, n)
        (_, _, xl, yl), (_, _, xr, yr) = seg["left"], seg["right"]
        return np.concatenate([xl[::-1], xr[1:]]), np.concatenate([yl[::-1], yr[1:]])

    def _gaps(self, u, n):
        """``self``: the signed distance between the two arms (self_gap.py), in L,
        where s in [-1, 1] from the centre; ``substrate``: min over each segment
        of y/(distance to its end), as on the half arch (sin(theta_end) at an
        end, the load point's height there)."""
        seg = self._segments(u, n, self.rtol)
        best, arms = None, {}
        for end, (s, th, x, z) in seg.items():
            sign = 1.0 if end == "right" else -1.0
            arms[end] = self._self_gap_arm(end, s, th, x, z)
            s, th, x, z = with_dips(s, th, x, z)
            gz, keep = self._arm_substrate_gap(end, u, s, th, z)
            here = smallest(gz, self.s_e + sign * s[keep], x[keep], z[keep])
            if best is None or here[0] < best[0]:
                best = here
        gap = arms_gap(arms["left"], arms["right"], self.s_e)
        flat = flat_gap(seg["left"], seg["right"], self.s_e)
        if flat is not None and (flat[0] < gap[0] or (abs(gap[1]["y"]) <= FLAT
                                                      and gap[0] >= -TOUCH_DEPTH)):
            # two arms that meet on the substrate meet along it (flat_gap), unless
            # one has crossed the other (a tip under a rolled tail's curl): its
            # depth is then the gap
            gap = flat
        return {"self": gap, "substrate": best}

    def _self_gap_arm(self, end, s, th, x, z):
        """The arm as the self gap sees it (self_gap.py): all of it."""
        sign = 1.0 if end == "right" else -1.0
        return Arm(s, x, z, sign * np.cos(th), -np.sin(th))

    def _arm_substrate_gap(self, end, u, s, th, z):
        """One arm's clearance of the substrate at its samples, as a ratio that stays
        finite at its own contact, and which samples it covers: (gap, mask)."""
        k = 0 if end == "right" else 3
        if end in self.rolling_ends:   # tangent at the contact; the tail curls up
            keep = s <= float(u[k])
            return rolled_substrate_gap(s, z, float(u[k]), self.phi)[keep], keep
        if end in self.lying_ends:       # leaves the substrate as f_y (s_c - s)^3 / 6
            keep = s <= float(u[k])
            return lying_substrate_gap(s, z, float(u[k]), float(u[k + 2]))[keep], keep
        if end in self.pressed_ends:     # tangent at the hinge, rising as kappa s^2/2
            return (rolled_substrate_gap(s, z, self.seg[end].length, float(u[k])),
                    np.ones(len(s), dtype=bool))
        if self.modes[end] == "lifted":  # its tip's height is the touch-down's
            keep = s < self.seg[end].length             # margin (lift_<end>)
            return substrate_gap(s, z, self.seg[end].length, th[-1])[keep], keep
        return substrate_gap(s, z, self.seg[end].length, th[-1]), np.ones(len(s), dtype=bool)
