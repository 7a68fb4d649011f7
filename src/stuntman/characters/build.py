"""Build the characters' MuJoCo models with ``mujoco.MjSpec`` from the data tables.

Two characters share one segment table and one joint table:

* ``skeleton3d``: free root (6 DOF) + 31 hinges (paper Fig. 5): head 1, neck 3, shoulder 2, elbow 2,
  wrist 2 (each side), waist 3, hip 3, knee 1, ankle 2 (each side). 37 DOF.
* ``terminator2d``: planar root (x, z, pitch) + 13 sagittal hinges: head, neck, shoulder, elbow, waist,
  hip, knee, ankle. 16 DOF. Its hand is merged into the forearm.

Bodies (segments): pelvis (de Leva lower trunk, the root), torso (mid + upper trunk, above the waist
joint at the omphalion), head, upper_arm, forearm, hand, thigh, shank, foot. Every body's inertial is set
explicitly from the table; geoms are massless collision and visual shapes.

Collision groups (contype/conaffinity bits): the world (floor, props) collides with everything; the trunk
with arms and legs; arms with the trunk and legs; legs with each other. Parent-child pairs are excluded
by MuJoCo. The planar terminator's arms swing beside the trunk and touch only the world. Each foot carries four contact spheres (heel and toe, medial and lateral), so the support
polygon is the convex hull of well-defined points.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from stuntman.characters import anthropometry as anth
from stuntman.characters import body as body_law
from stuntman.characters import joints as jt
from stuntman.characters import torque_velocity as tv
from stuntman.characters.poses import POSES_DEG

# Collision bits.
BIT_WORLD, BIT_TRUNK, BIT_ARM, BIT_LEG = 1, 2, 4, 8
COLLIDES_WITH = {
    BIT_WORLD: BIT_WORLD | BIT_TRUNK | BIT_ARM | BIT_LEG,
    BIT_TRUNK: BIT_WORLD | BIT_ARM | BIT_LEG,
    BIT_ARM: BIT_WORLD | BIT_TRUNK | BIT_LEG,
    BIT_LEG: BIT_WORLD | BIT_TRUNK | BIT_ARM | BIT_LEG,
}

# The planar terminator's arms swing in planes beside the trunk, so they never meet it or the legs.
COLLIDES_WITH_PLANAR = {
    BIT_WORLD: COLLIDES_WITH[BIT_WORLD],
    BIT_TRUNK: BIT_WORLD | BIT_LEG,
    BIT_ARM: BIT_WORLD,
    BIT_LEG: BIT_WORLD | BIT_TRUNK | BIT_LEG,
}

# Contact softness: stiffer than MuJoCo's default (0.02, 1) to keep foot and hand penetration small
# (see shared/reference/3d-control-findings.md). Time constant must stay >= 2 time steps.
CONTACT_SOLREF = (0.008, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
JOINT_DAMPING_NMS = 0.5  # passive joint damping, N m s / rad
FOOT_SPHERE_RADIUS_FRAC = 0.0115  # of stature (2 cm at 1.74 m)

# Default position-servo gains (per actuator): kp = KP_PER_NM x the larger torque limit (N m / rad),
# kv = KV_PER_NM x the limit (N m s / rad). Controllers replace these on activation.
KP_PER_NM = 4.0
KV_PER_NM = 0.15

KINDS = ("skeleton3d", "terminator2d")

_RGBA = {
    "skin": (0.85, 0.70, 0.58, 1.0),
    "trunk": (0.25, 0.40, 0.70, 1.0),
    "leg": (0.30, 0.30, 0.35, 1.0),
    "foot": (0.15, 0.15, 0.15, 1.0),
    "right": (0.60, 0.25, 0.25, 1.0),
}


@dataclasses.dataclass(frozen=True)
class CharacterInfo:
    """What the rest of the package needs to know about a built character (names are unprefixed)."""

    kind: str
    height_m: float
    mass_kg: float
    planar: bool
    root_joints: tuple[str, ...]
    hinges: tuple[str, ...]  # actuator i drives hinge i
    torque_lo: np.ndarray  # (nu,) negative-direction limits, N m (positive numbers)
    torque_hi: np.ndarray  # (nu,) positive-direction limits
    range_rad: np.ndarray  # (nu, 2)
    bodies: tuple[str, ...]
    body_mass_expected: dict[str, float]  # body -> kg from the segment table
    foot_geoms: dict[str, tuple[str, ...]]  # "l"/"r" -> contact sphere geom names
    foot_sole_z: float  # sole height below the ankle joint (m, positive)
    foot_heel_x: float  # contact point of the heel spheres, ahead of the ankle (m, negative)
    foot_toe_x: float  # contact point of the toe spheres, ahead of the ankle (m)
    standing_pelvis_height_m: float  # pelvis (hip centre) height in the "stand" pose, feet flat
    sex: str = "male"
    # servo-gain basis per actuator (N m): the reference strength scaled by body size only (characters.body)
    gain_strength: np.ndarray | None = None
    time_scale: float = 1.0  # sqrt(h / h_ref): damping gains are multiplied by it (characters.body)
    w_max_rad_s: np.ndarray | None = None  # (nu,) torque-velocity w_max per hinge (characters.torque_velocity)
    # (nu,) torque-velocity damping c = T0 / w_max in each hinge's dof_damping (zeros unless enabled); the
    # actuator bank takes it out of the servos' derivative gains
    tv_damping: np.ndarray | None = None

    @property
    def nu(self) -> int:
        return len(self.hinges)

    def pose_vector(self, pose: str | dict[str, float]) -> np.ndarray:
        """Target vector (rad, actuator order) for a named pose or a {joint: deg} dict."""
        table = POSES_DEG[pose] if isinstance(pose, str) else pose
        out = np.zeros(self.nu)
        for i, name in enumerate(self.hinges):
            base = name[:-2] if name[-2:] in ("_l", "_r") else name
            deg = table.get(name, table.get(base, 0.0))
            out[i] = np.deg2rad(deg)
        lo, hi = self.range_rad[:, 0], self.range_rad[:, 1]
        return np.clip(out, lo, hi)


def _inertia(seg: anth.Segment, mass: float, length: float, long_axis: str = "z") -> np.ndarray:
    """Principal moments about (x, y, z) of the body frame."""
    i_sag = mass * (seg.r_sag * length) ** 2
    i_trans = mass * (seg.r_trans * length) ** 2
    i_long = mass * (seg.r_long * length) ** 2
    if long_axis == "z":  # upright segment: x antero-posterior (sagittal axis), y medio-lateral
        return np.array([i_sag, i_trans, i_long])
    # foot: long axis is x; medio-lateral y; vertical z gets the remaining (sagittal) radius
    return np.array([i_long, i_trans, i_sag])


def _combine(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """Combine point-mass-offset diagonal inertias (mass, com, diag I at com) into one body inertial."""
    m = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / m
    inertia = np.zeros((3, 3))
    for mi, ci, di in parts:
        d = ci - com
        inertia += np.diag(di) + mi * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return m, com, inertia


def _set_inertial(body, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = [float(v) for v in com]
    if inertia.ndim == 1:
        body.inertia = [float(v) for v in inertia]
    else:
        body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2],
                            inertia[0, 1], inertia[0, 2], inertia[1, 2]]


def _geom(body, name: str, gtype, size, pos=(0, 0, 0), fromto=None, bits=BIT_TRUNK, rgba="skin",
          quat=None, table=COLLIDES_WITH):
    g = body.add_geom(name=name, type=gtype, size=list(size) + [0.0] * (3 - len(size)))
    if fromto is not None:
        g.fromto = list(fromto)
    else:
        g.pos = list(pos)
    if quat is not None:
        g.quat = list(quat)
    g.contype = bits
    g.conaffinity = table[bits]
    g.condim = 3
    g.friction = [1.0, 0.005, 0.0001]
    g.solref = list(CONTACT_SOLREF)
    g.solimp = list(CONTACT_SOLIMP)
    g.density = 0.0
    g.mass = 0.0
    g.rgba = list(_RGBA[rgba])
    return g


def build_character(kind: str, height_m: float = anth.REFERENCE_HEIGHT_M,
                    mass_kg: float = anth.REFERENCE_MASS_KG, sex: str = "male",
                    torque_velocity: bool | None = None,
                    ankle_rom: str = jt.DEFAULT_ANKLE_ROM) -> tuple[mujoco.MjSpec, CharacterInfo]:
    """Build one character as a standalone spec whose root body is ``pelvis`` at the world origin.

    The returned spec has actuators (position servos with torque limits) and named keyframes per pose.
    Segments come from de Leva's table for ``sex``; torque limits and default servo gains follow the
    strength scaling law of ``characters.body``. ``torque_velocity`` adds the torque-velocity limit of
    ``characters.torque_velocity`` (a joint damping T0 / w_max per hinge; None: the kind's default,
    ``characters.torque_velocity.DEFAULT_BY_KIND``: on for the terminator, opt-in for the skeleton). ``ankle_rom``
    picks the ankle dorsiflexion stop (``characters.joints.ANKLE_DORSIFLEXION_STOP_DEG``: "active", the default,
    or "weight-bearing"). Attach it to a world with ``stuntman.sim.world``.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown character {kind!r}; valid: {', '.join(KINDS)}")
    if not (1.2 <= height_m <= 2.2 and 30.0 <= mass_kg <= 150.0):
        raise ValueError(f"height {height_m} m / mass {mass_kg} kg outside the adult range "
                         "(1.2-2.2 m, 30-150 kg)")
    jt.check_ankle_rom(ankle_rom)
    planar = kind == "terminator2d"
    sh = height_m / anth.REFERENCE_HEIGHT_M  # length scale
    S = anth.segments(sex)

    def L(seg: str) -> float:
        return S[seg].length_m * sh

    def M(seg: str) -> float:
        return S[seg].mass_frac * mass_kg

    spec = mujoco.MjSpec()
    spec.modelname = kind
    spec.compiler.degree = False  # every angle in this package is in radians
    geom = functools.partial(_geom, table=COLLIDES_WITH_PLANAR if planar else COLLIDES_WITH)
    world = spec.worldbody

    ankle_h = anth.ANKLE_HEIGHT_FRAC * height_m
    hip_w = anth.HIP_HALF_WIDTH_FRAC * height_m
    sho_w = anth.SHOULDER_HALF_WIDTH_FRAC * height_m
    sho_drop = anth.SHOULDER_DROP_FRAC * height_m
    depth = anth.TRUNK_DEPTH_FRAC * height_m
    width = anth.TRUNK_WIDTH_FRAC * height_m
    z_omph = L("lower_trunk")
    z_supra = L("mid_trunk") + L("upper_trunk")  # in the torso frame (origin at omphalion)
    neck_len = height_m - (ankle_h + L("shank") + L("thigh") + L("lower_trunk") + z_supra) - L("head")
    expected: dict[str, float] = {}

    # --- pelvis (lower trunk), the root -----------------------------------------------------------
    pelvis = world.add_body(name="pelvis")
    if planar:
        pelvis.add_joint(name="root_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        pelvis.add_joint(name="root_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
        pelvis.add_joint(name="root_pitch", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
        root_joints = ("root_x", "root_z", "root_pitch")
    else:
        pelvis.add_freejoint(name="root")
        root_joints = ("root",)
    seg = S["lower_trunk"]
    _set_inertial(pelvis, M("lower_trunk"), np.array([0, 0, z_omph * (1 - seg.cm_frac)]),
                  _inertia(seg, M("lower_trunk"), L("lower_trunk")))
    expected["pelvis"] = M("lower_trunk")
    geom(pelvis, "pelvis_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.55 * depth],
          fromto=[0, -0.7 * hip_w, 0.35 * z_omph, 0, 0.7 * hip_w, 0.35 * z_omph], rgba="trunk")

    # --- torso (mid + upper trunk), waist joints at the omphalion ---------------------------------
    torso = pelvis.add_body(name="torso", pos=[0, 0, z_omph])
    mid, up = S["mid_trunk"], S["upper_trunk"]
    parts = [
        (M("mid_trunk"), np.array([0, 0, L("mid_trunk") * (1 - mid.cm_frac)]),
         _inertia(mid, M("mid_trunk"), L("mid_trunk"))),
        (M("upper_trunk"), np.array([0, 0, z_supra - L("upper_trunk") * up.cm_frac]),
         _inertia(up, M("upper_trunk"), L("upper_trunk"))),
    ]
    _set_inertial(torso, *_combine(parts))
    expected["torso"] = M("mid_trunk") + M("upper_trunk")
    geom(torso, "abdomen_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.45 * depth],
          fromto=[0, -0.35 * width, 0.45 * L("mid_trunk"), 0, 0.35 * width, 0.45 * L("mid_trunk")],
          rgba="trunk")
    geom(torso, "chest_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.5 * depth],
          fromto=[0, -0.36 * width, z_supra - 0.55 * depth, 0, 0.36 * width, z_supra - 0.55 * depth],
          rgba="trunk")

    # --- head (neck joints at the suprasternale, head nod at the mid-gonion level) ---------------
    head = torso.add_body(name="head", pos=[0, 0, z_supra])
    seg = S["head"]
    vertex = neck_len + L("head")
    _set_inertial(head, M("head"), np.array([0, 0, vertex - seg.cm_frac * L("head")]),
                  _inertia(seg, M("head"), L("head")))
    expected["head"] = M("head")
    geom(head, "head_geom", mujoco.mjtGeom.mjGEOM_SPHERE, [0.5 * L("head")],
          pos=[0.01 * sh, 0, vertex - 0.5 * L("head")], rgba="skin")
    geom(head, "neck_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.025 * height_m],
          fromto=[0, 0, 0.0, 0, 0, neck_len], rgba="skin")

    # --- arms --------------------------------------------------------------------------------------
    for side, sgn in (("l", 1.0), ("r", -1.0)):
        rgba = "skin" if side == "l" else "right"
        ua = torso.add_body(name=f"upper_arm_{side}", pos=[0, sgn * sho_w, z_supra - sho_drop])
        seg = S["upper_arm"]
        _set_inertial(ua, M("upper_arm"), np.array([0, 0, -seg.cm_frac * L("upper_arm")]),
                      _inertia(seg, M("upper_arm"), L("upper_arm")))
        expected[ua.name] = M("upper_arm")
        geom(ua, f"upper_arm_{side}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.024 * height_m],
              fromto=[0, 0, -0.05 * L("upper_arm"), 0, 0, -0.9 * L("upper_arm")], bits=BIT_ARM, rgba=rgba)
        fa = ua.add_body(name=f"forearm_{side}", pos=[0, 0, -L("upper_arm")])
        seg = S["forearm"]
        fa_parts = [(M("forearm"), np.array([0, 0, -seg.cm_frac * L("forearm")]),
                     _inertia(seg, M("forearm"), L("forearm")))]
        geom(fa, f"forearm_{side}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.02 * height_m],
              fromto=[0, 0, -0.1 * L("forearm"), 0, 0, -0.92 * L("forearm")], bits=BIT_ARM, rgba=rgba)
        hseg = S["hand"]
        hand_parts = [(M("hand"), np.array([0, 0, -hseg.cm_frac * L("hand")]),
                       _inertia(hseg, M("hand"), L("hand")))]
        if planar:  # hand merged into the forearm
            shifted = [(m_, c_ + np.array([0, 0, -L("forearm")]), i_) for m_, c_, i_ in hand_parts]
            _set_inertial(fa, *_combine(fa_parts + shifted))
            expected[fa.name] = M("forearm") + M("hand")
            geom(fa, f"hand_{side}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.02 * height_m],
                  fromto=[0, 0, -L("forearm") - 0.2 * L("hand"), 0, 0, -L("forearm") - 0.9 * L("hand")],
                  bits=BIT_ARM, rgba="skin")
        else:
            _set_inertial(fa, *fa_parts[0])
            expected[fa.name] = M("forearm")
            hand = fa.add_body(name=f"hand_{side}", pos=[0, 0, -L("forearm")])
            _set_inertial(hand, *hand_parts[0])
            expected[hand.name] = M("hand")
            geom(hand, f"hand_{side}_geom", mujoco.mjtGeom.mjGEOM_BOX,
                  [0.012 * height_m, 0.025 * height_m, 0.45 * L("hand")],
                  pos=[0, 0, -0.55 * L("hand")], bits=BIT_ARM, rgba="skin")

    # --- legs --------------------------------------------------------------------------------------
    foot_len = L("foot")
    heel_x = -anth.HEEL_BEHIND_ANKLE_FRAC * foot_len
    toe_x = heel_x + foot_len
    foot_w = anth.FOOT_WIDTH_FRAC * height_m
    r_sphere = FOOT_SPHERE_RADIUS_FRAC * height_m
    foot_geoms: dict[str, tuple[str, ...]] = {}
    for side, sgn in (("l", 1.0), ("r", -1.0)):
        th = pelvis.add_body(name=f"thigh_{side}", pos=[0, sgn * hip_w, 0])
        seg = S["thigh"]
        _set_inertial(th, M("thigh"), np.array([0, 0, -seg.cm_frac * L("thigh")]),
                      _inertia(seg, M("thigh"), L("thigh")))
        expected[th.name] = M("thigh")
        geom(th, f"thigh_{side}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.036 * height_m],
              fromto=[0, 0, -0.12 * L("thigh"), 0, 0, -0.88 * L("thigh")], bits=BIT_LEG,
              rgba="leg" if side == "l" else "right")
        sk = th.add_body(name=f"shank_{side}", pos=[0, 0, -L("thigh")])
        seg = S["shank"]
        _set_inertial(sk, M("shank"), np.array([0, 0, -seg.cm_frac * L("shank")]),
                      _inertia(seg, M("shank"), L("shank")))
        expected[sk.name] = M("shank")
        geom(sk, f"shank_{side}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.027 * height_m],
              fromto=[0, 0, -0.08 * L("shank"), 0, 0, -0.88 * L("shank")], bits=BIT_LEG,
              rgba="leg" if side == "l" else "right")
        ft = sk.add_body(name=f"foot_{side}", pos=[0, 0, -L("shank")])
        seg = S["foot"]
        _set_inertial(ft, M("foot"),
                      np.array([heel_x + seg.cm_frac * foot_len, 0, -0.5 * ankle_h]),
                      _inertia(seg, M("foot"), foot_len, long_axis="x"))
        expected[ft.name] = M("foot")
        sole_z = -ankle_h
        # visual-only foot shape (no collisions): the spheres below carry the contacts
        vis = geom(ft, f"foot_{side}_shape", mujoco.mjtGeom.mjGEOM_BOX,
                    [0.5 * foot_len, 0.5 * foot_w, 0.35 * ankle_h],
                    pos=[heel_x + 0.5 * foot_len, 0, sole_z + 0.4 * ankle_h], bits=BIT_LEG, rgba="foot")
        vis.contype = 0
        vis.conaffinity = 0
        names = []
        for tag, x in (("heel", heel_x + r_sphere), ("toe", toe_x - r_sphere)):
            for lat, y in (("med", -sgn * (0.5 * foot_w - r_sphere)), ("lat", sgn * (0.5 * foot_w - r_sphere))):
                gname = f"foot_{side}_{tag}_{lat}"
                geom(ft, gname, mujoco.mjtGeom.mjGEOM_SPHERE, [r_sphere], pos=[x, y, sole_z + r_sphere],
                     bits=BIT_LEG, rgba="foot")
                names.append(gname)
        foot_geoms[side] = tuple(names)

    # --- hinges and actuators ---------------------------------------------------------------------
    hinge_rows = jt.expand(planar)
    bodies = {b.name: b for b in spec.bodies}
    head_nod_z = neck_len  # mid-gonion level above the suprasternale
    hinges, t_lo, t_hi, ranges = [], [], [], []
    inertia_scale = (mass_kg / anth.REFERENCE_MASS_KG) * sh * sh  # exactly 1.0 for the reference body
    for row, jname, bname, axis in hinge_rows:
        if planar and row.body == "hand":
            continue
        body = bodies[bname]
        pos = [0, 0, head_nod_z] if row.name == "head_flexion" else [0, 0, 0]
        j = body.add_joint(name=jname, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), pos=pos)
        rom = jt.range_deg(row, ankle_rom)
        j.range = [np.deg2rad(rom[0]), np.deg2rad(rom[1])]
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.damping = [JOINT_DAMPING_NMS, 0.0, 0.0]  # linear term only
        j.armature = row.armature * inertia_scale  # scales as the segments' inertia (m h^2)
        j.solref_limit = [0.01, 1.0]
        hinges.append(jname)
        t_lo.append(row.torque_nm[0])
        t_hi.append(row.torque_nm[1])
        ranges.append(np.deg2rad(rom))
    # strength that scales with the body (characters.body): exactly the table for the reference body
    size = body_law.size_scale(height_m, mass_kg)
    t_scale = body_law.time_scale(height_m)
    gain_strength = np.maximum(np.array(t_lo, float), np.array(t_hi, float)) * size
    strength = size * body_law.sex_factors(hinges, sex)
    t_lo = list(np.array(t_lo, float) * strength)
    t_hi = list(np.array(t_hi, float) * strength)
    w_max = np.array([tv.w_max(j) for j in hinges])
    if torque_velocity is None:
        torque_velocity = tv.default_for(kind)
    tv_c = np.maximum(t_lo, t_hi) / w_max if torque_velocity else np.zeros(len(hinges))
    if torque_velocity:
        for jname, c in zip(hinges, tv_c):
            spec.joint(jname).damping = [JOINT_DAMPING_NMS + float(c), 0.0, 0.0]
    # actuators in hinge order
    for jname, lo, hi, g in zip(hinges, t_lo, t_hi, gain_strength):
        a = spec.add_actuator(name=jname, target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=KP_PER_NM * float(g), kv=KV_PER_NM * float(g) * t_scale)
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-lo, hi]

    # sensors on the whole character (subtree of the pelvis)
    spec.add_sensor(name="com", type=mujoco.mjtSensor.mjSENS_SUBTREECOM,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname="pelvis")
    spec.add_sensor(name="com_vel", type=mujoco.mjtSensor.mjSENS_SUBTREELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname="pelvis")
    # (the loads audit, sim.loads, reads contact and joint-stop forces from MuJoCo's constraint data once per
    # 10 ms: sensors for them would be evaluated at every physics step)

    standing_pelvis = ankle_h + (L("shank") + L("thigh")) * np.cos(np.deg2rad(2.5))
    info = CharacterInfo(
        kind=kind, height_m=height_m, mass_kg=mass_kg, planar=planar, root_joints=root_joints,
        hinges=tuple(hinges), torque_lo=np.array(t_lo, float), torque_hi=np.array(t_hi, float),
        range_rad=np.array(ranges), bodies=tuple(b.name for b in spec.bodies if b.name != "world"),
        body_mass_expected=expected, foot_geoms=foot_geoms, foot_sole_z=ankle_h,
        foot_heel_x=heel_x + r_sphere, foot_toe_x=toe_x - r_sphere,
        standing_pelvis_height_m=float(standing_pelvis), sex=sex, gain_strength=gain_strength,
        time_scale=t_scale, w_max_rad_s=w_max, tv_damping=tv_c,
    )
    return spec, info
