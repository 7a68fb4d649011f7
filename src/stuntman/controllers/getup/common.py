"""What the 3D get-up controllers share (``rollover``, ``prone-to-standing``, ``prone-to-all-fours``,
``supine-to-standing``, and ``kip``'s rise path): the lying conditions, contact tests, the keyframe
finite-state-machine base class and the two-stage rise path. Not a controller module: the registry skips it.

Orientation of a lying body: ``Sensors.heading`` (the pelvis yaw) is undefined when the pelvis is on its
back or front, so these controllers use the torso's axes instead: ``trunk_fwd[2]`` (the anterior axis' z
component) is +1 supine, 0 on a side and -1 prone (``Sensors.orientation``).
"""

from __future__ import annotations

import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.controller import Controller
from stuntman.control.phases import PhaseMachine
from stuntman.sim.geometry import convex_hull, signed_distance

CHARACTERS = ("skeleton3d",)



def two_stage_path(q0: np.ndarray, q1: np.ndarray, q2: np.ndarray, p: float) -> np.ndarray:
    """Joint targets along q0 -> q1 -> q2 at progress p in [0, 1] (linear, q1 at p = 0.5): the rise paths."""
    if p < 0.5:
        a = 2.0 * p
        return (1.0 - a) * q0 + a * q1
    a = 2.0 * p - 1.0
    return (1.0 - a) * q1 + a * q2


def body_touches(s, name: str) -> bool:
    """Body ``name`` touches something (the floor, a prop, another body)."""
    return bool(s.body_contact[s.character.body_index[name]])


def any_body_touches(s, names) -> bool:
    """One of the bodies ``names`` touches something."""
    bi = s.character.body_index
    return any(bool(s.body_contact[bi[n]]) for n in names)


def contact_hull_margin(s, bodies, point) -> float:
    """Signed distance (m, > 0 inside) of the horizontal ``point`` (x, y) to the convex hull of the points where
    the bodies ``bodies`` touch something; ``-inf`` where none of them touches."""
    cps = s.contact_points
    pts = [(p[0], p[1]) for b in bodies for p in cps.get(b, ())]
    hull = convex_hull(pts) if pts else []
    return signed_distance(hull, (float(point[0]), float(point[1]))) if hull else -math.inf


def deg_vec(info, pose) -> np.ndarray:
    """The joint-target vector of ``pose`` ({joint: deg}; joints not named are 0)."""
    return info.pose_vector(dict(pose))


SUPINE, SIDE, PRONE = C.lying("supine"), C.lying("side"), C.lying("prone")


class KeyframeFSM(PhaseMachine, Controller):
    """Shared machinery of the keyframe get-ups: phase bookkeeping (``control.phases.PhaseMachine``:
    ``phase``, ``t_phase``, ``_go``, ``phase_time``) and the hinge index (``idx``, ``_j``); a subclass
    implements ``step``."""

    characters = CHARACTERS
    sustaining = False

    def __init__(self, info, params=None):
        super().__init__(info, params)
        self.idx = {n: i for i, n in enumerate(info.hinges)}
        self.lo, self.hi = info.range_rad[:, 0], info.range_rad[:, 1]
        self.phase = None
        self.t_phase = 0.0

    def _j(self, name: str) -> int:
        return self.idx[name]
