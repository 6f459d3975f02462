"""A full arch whose rolled spring end's lifted tip rests on the other arm.

A rolled spring end (spring_tail.py) lifts its tip, which its spring pulls
horizontally, f_x = -k dx, dx the tip's. On a deep arch folding
asymmetrically that tip can come down on the other arm's loaded rod, beside
the other end, as a friction end's rolled tip does (tip_on_arm.py). This model
holds it there: the two push on each other with a frictionless force N >= 0
along the arm's normal, and the contact point may slide along the arm. It is
the tip on an arm's geometry with the spring tail's loads:

* the toucher's tail, from its tip (moment-free, angle ``theta_tip``) under
  the push N n *and the spring's* (f_x, 0), to its rolling contact, where
  theta = pi;
* its loaded segment, from that contact under N n plus (f_x, f_y): f_x the
  spring's at the tip, f_y the frictionless contact's;
* the other's two pieces as for a friction toucher.

The unknowns are the tip on an arm's, the toucher's ``theta_tip`` being the
spring tail's; the spring's condition f_x + k dx = 0 reads dx at the tip. The
margins, the hold's rules and the Jacobian (the chain rule through the shots)
are the tip on an arm's. Released (N = 0), the arch is the spring tail's again.
"""
from __future__ import annotations

import numpy as np

from .spring_tail import FullArchSpringTail
from .tip_on_arm import FullArchTipOnArm


class FullArchSpringTipOnArm(FullArchTipOnArm):
    """A rolled spring end's lifted tip held on the other arm's loaded rod."""

    DX_AT_TIP = True        # the spring's point
    RELEASED = FullArchSpringTail

    @staticmethod
    def _spring_tails(toucher) -> frozenset:
        return frozenset({toucher})

    @staticmethod
    def _tip_angle(full, u, toucher) -> float:
        return float(u[full._tip_index(toucher)])      # the spring tail's own unknown

    def _tail_force(self, Ft, u):
        """The push plus the spring's pull at the tip, (f_x, 0) in the toucher's frame."""
        return np.array([Ft[0] + u[1 if self.toucher == "right" else 4], Ft[1]])

    def as_collocation(self, u):   # pragma: no cover - guarded by the protocol
        raise ValueError("collocation does not follow a rolled spring end")

