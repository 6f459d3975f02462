"""How an end meets the substrate: supports, their modes and the friction law.

Each support contributes one horizontal condition ``h(obs) = 0`` to the model,
which depends on its current *mode*:

==============  ===========================  ==================================
mode            condition                    used by
==============  ===========================  ==================================
``stuck``       ``dx - dx_stick = 0``        friction ends that stick; pinned; clamped
``slip_out``    ``f_x + mu f_y = 0``         friction ends sliding outward
``slip_in``     ``f_x - mu f_y = 0``         friction ends sliding inward
``spring``      ``f_x + k dx = 0``           spring ends (paper Eq. 19)
``free``        ``f_x = 0``                  frictionless ends
``lifted``      ``f_x = 0``, ``f_y = 0``     an end off the substrate (full_arch.py);
                                             a spring end's ``f_x + k dx = 0``
==============  ===========================  ==================================

Amontons-Coulomb, quasi-static (these rules define the answers):

* a stuck end stays put while ``|f_x| <= mu f_y``; it starts to slip, in the
  direction that ``f_x`` pushes it, when ``|f_x|`` reaches ``mu f_y``;
* a slipping end carries ``f_x = -mu f_y sign(v)`` and sticks again when its
  velocity ``v`` (along the loading) reverses; a reversal of the loading
  reverses it, so slipping ends re-stick at every turning waypoint;
* contact is unilateral: ``f_y >= 0``. Friction, frictionless and spring ends
  lift off when ``f_y`` returns to 0; pinned ends are hinges and clamped ends
  clamps: both hold either way.

Every end but a clamped one is moment-free (curvature = phi, its natural
value); a clamped end keeps its position and its tangent angle (theta = phi)
and carries a moment reaction.
"""
from __future__ import annotations

from dataclasses import dataclass

SUPPORTS = ("friction", "pinned", "spring", "frictionless", "clamped")


@dataclass(frozen=True)
class Support:
    kind: str
    mu: float = 0.0
    k: float = 0.0

    @property
    def has_friction(self) -> bool:
        return self.kind == "friction"

    @property
    def unilateral(self) -> bool:
        return self.kind not in ("pinned", "clamped")

    def initial_mode(self) -> str:
        return {"friction": "stuck", "pinned": "stuck", "clamped": "stuck", "spring": "spring",
                "frictionless": "free"}[self.kind]

    def condition(self, mode: str, obs: dict, grad: dict, dx_stick: float):
        """Horizontal condition of this end and its gradient in the unknowns."""
        if mode == "stuck":
            return obs["dx"] - dx_stick, grad["dx"]
        if mode == "slip_out":
            return obs["fx"] + self.mu * obs["fy"], grad["fx"] + self.mu * grad["fy"]
        if mode == "slip_in":
            return obs["fx"] - self.mu * obs["fy"], grad["fx"] - self.mu * grad["fy"]
        if mode == "spring" or (mode == "lifted" and self.kind == "spring"):
            # lifted, the spring still pulls the tip
            return obs["fx"] + self.k * obs["dx"], grad["fx"] + self.k * grad["dx"]
        if mode in ("free", "lifted"):
            return obs["fx"], grad["fx"]
        raise ValueError(f"unknown mode {mode!r}")

    def friction_margin(self, obs: dict) -> dict[str, float]:
        """For a stuck friction end: how far each slip direction is from onset (>= 0 is stuck)."""
        return {"slip_out": self.mu * obs["fy"] + obs["fx"],
                "slip_in": self.mu * obs["fy"] - obs["fx"]}


def departure(support, slip: str) -> str:
    """The mode a stuck end takes where its friction margin ``slip`` reaches zero:
    that slip direction for a friction end. A frictionless tip held on the axis by
    its mirror image's push alone (the half arch's ``at_axis``; margin f_x, mu = 0)
    leaves the axis free instead: it has no friction to slip against."""
    return slip if support.has_friction else "free"


def holds_nothing_sideways(support) -> bool:
    """Whether the end carries no horizontal force in any mode: frictionless, or
    on a spring of k = 0. Two such ends under a free indenter leave the arch's
    sideways slide free (``FullArch.loose``)."""
    return support.kind == "frictionless" or (support.kind == "spring" and support.k == 0.0)


def other_end(end: str) -> str:
    """The full arch's other end: 'left' for 'right', and back."""
    return "left" if end == "right" else "right"


def slip_sign(mode: str) -> int:
    """+1 for outward slip, -1 for inward, 0 otherwise."""
    return {"slip_out": 1, "slip_in": -1}.get(mode, 0)


def state_name(mode: str, kind: str) -> str:
    """The points table's ``state`` column: stuck | slip_out | slip_in | lifted,
    or the support's own name for ends that have no friction states."""
    if kind in ("pinned", "clamped"):
        return kind
    if kind == "spring" and mode != "lifted":
        return "spring"          # also where touching tips hold it (spring_tail.py)
    if mode in ("slip_out", "slip_in", "stuck", "lifted"):
        return mode
    return {"free": "sliding_free"}[mode]
