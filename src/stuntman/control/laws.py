"""Shared control laws: the ankle (centre-of-pressure) balance law of the inverted-pendulum ankle strategy.

The body is balanced like an inverted pendulum on the ankles (paper 6.1.1, after Fitzpatrick et al. 1992):
each tick the law chooses where the centre of pressure (COP) under the feet should be, relative to the
ankle, along one axis (sagittal: along the heading; frontal: to the left):

    cop = d + kx (d - ref) + kv v          (``cop_offset_m``)

where ``d`` is the COM's horizontal offset from the ankle and ``v`` its velocity along that axis: the
COM's projection (which alone holds the body still) plus a PD term that pushes the COM back toward the
reference point ``ref`` (a COP beyond the COM accelerates the COM away from it). The COP is clamped inside
the foot (``clamp``), and the ankle torque that puts it there for a foot carrying ``share`` of the weight is
``-share M g cop`` (``cop_ankle_torque_nm``: a COP ahead of the ankle needs plantarflexion, a negative
dorsiflexion torque). The controllers realise that torque through their ankle servos (``torque_target``).

Every function is plain float arithmetic in a fixed order, so a controller that used to write the law
out gets bit-identical results from it.
"""

from __future__ import annotations


def cop_offset_m(offset_m: float, vel_m_s: float, kx_m_per_m: float, kv_s: float, ref_m: float = 0.0) -> float:
    """The desired COP (m, relative to the ankle along the axis) for a COM at ``offset_m`` from the ankle
    moving at ``vel_m_s``: ``offset + kx (offset - ref) + kv vel`` (not clamped)."""
    return offset_m + kx_m_per_m * (offset_m - ref_m) + kv_s * vel_m_s


def clamp(x: float, lo: float, hi: float) -> float:
    """``x`` limited to [lo, hi] (``max(lo, min(hi, x))``: ``lo`` wins if the interval is empty)."""
    return max(lo, min(hi, x))


def cop_ankle_torque_nm(cop_m: float, weight_n: float, share: float = 0.5) -> float:
    """The sagittal ankle (dorsiflexion) torque that puts the COP ``cop_m`` ahead of an ankle carrying
    ``share`` of the body weight ``weight_n``: ``-share weight cop``."""
    return -share * weight_n * cop_m


def ankle_cop_torque(offset_m: float, vel_m_s: float, kx_m_per_m: float, kv_s: float, ref_m: float,
                     lo_m: float, hi_m: float, weight_n: float, share: float = 0.5) -> tuple[float, float]:
    """The whole sagittal law in one call: (clamped COP in m, dorsiflexion torque in N m per ankle)."""
    cop = clamp(cop_offset_m(offset_m, vel_m_s, kx_m_per_m, kv_s, ref_m), lo_m, hi_m)
    return cop, cop_ankle_torque_nm(cop, weight_n, share)
