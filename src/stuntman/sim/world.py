"""The world: one MuJoCo model holding the ground, optional props and one or more characters.

Each character is built as its own spec and attached with a name prefix (``"<name>/"``), so several
characters (each later driven by its own supervisor) live in one model from day one. Props are static
(chair, stairs) or free (ball) bodies. The world also places each character in its initial state; after
that nothing in the package writes to the state again (see ``sim.audit``).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from stuntman.characters import CharacterInfo, build_character
from stuntman.characters.build import BIT_WORLD, COLLIDES_WITH, CONTACT_SOLIMP, CONTACT_SOLREF
from stuntman.characters import torque_velocity as tv_mod
from stuntman.sim.constants import TIMESTEP_S

GROUND_FRICTION = 1.0  # default sliding friction coefficient of the floor (and the stairs)
# The floor's friction is the one every floor contact uses: floor (and stairs) geoms have a higher contact
# priority than the body's, so MuJoCo takes their friction, solref and solimp instead of mixing (the
# element-wise maximum would make any floor friction below the body geoms' 1.0 ineffective). With equal
# solref/solimp on both sides and the default friction, priority and mixing give the same numbers.
FLOOR_PRIORITY = 1
FRICTION_RANGE = (0.1, 2.0)  # accepted floor friction coefficients (ice-like to rubber on concrete)
FLOOR_PROPS = ("stairs",)  # props whose surfaces are floor (take the floor friction); chair and ball keep 1.0
# Floor contact parameters, by name (solref, solimp): every contact with the floor or the stairs uses the
# floor's (priority). "damped" (DEFAULT_FLOOR_CONTACT): a 12 ms time constant and a 5 mm impedance ramp from
# 0.90 to 0.95; the default of worlds whose characters all default to the torque-velocity limits (the
# terminator; default_floor_contact). "stiff" is the body geoms' own (characters.build.CONTACT_SOLREF/SOLIMP),
# the default before issue 13 and still the skeleton's (scenario parameter floor_contact=NAME chooses). These two rows and the
# body geoms' CONTACT_SOLREF/SOLIMP are all the contact parameters there are. Measured in walk-3d seed 0
# with the torque-velocity limits on (benchmarks/foot_contacts.py, every physics step, 21.4 s of walking):
# "damped" 5 losses of all foot contact (2-12 ms each), deepest foot penetration 9.4 mm walking, 0.56 mm in
# quiet standing; "stiff" 31 losses (2-6 ms), 5.3 mm walking, 0.12 mm standing. (Without the limits:
# "stiff" 269 losses, "damped" 25.)
FLOOR_CONTACTS = {
    "stiff": (CONTACT_SOLREF, CONTACT_SOLIMP),
    "damped": ((0.012, 1.0), (0.9, 0.95, 0.005, 0.5, 2.0)),
}
DEFAULT_FLOOR_CONTACT = "damped"
GROUND_HALF_SIZE_M = 50.0
PROPS = ("chair", "stairs", "ball")
INITIAL_FOOT_PENETRATION_M = 0.0005
LEG_JOINT_PREFIXES = ("hip", "knee", "ankle")
# "stand": soles levelled, feet on the floor. "ground": the root orientation as given and the lowest
# collision geom on the floor (lying, kneeling). "seat": pelvis and thighs on the chair's seat.
PLACEMENTS = ("stand", "ground", "seat")  # feet start this far into the floor, so contacts exist at t = 0


@dataclasses.dataclass
class CharacterConfig:
    """Where and how a character starts. ``pose`` names an entry of ``characters.POSES_DEG``."""

    kind: str
    name: str = "c0"
    height_m: float = 1.74
    mass_kg: float = 73.0
    sex: str = "male"  # de Leva's segment table and the strength factor (characters.body)
    # torque-velocity limits (characters.torque_velocity); None: the kind's default (its DEFAULT_BY_KIND)
    torque_velocity: bool | None = None
    # ankle dorsiflexion stop (characters.joints.ANKLE_DORSIFLEXION_STOP_DEG): "active" or "weight-bearing"
    ankle_rom: str = "active"
    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0
    pose: str = "stand"
    joint_noise_rad: float = 0.0  # uniform noise added to the initial joint angles (seeded)
    placement: str = "stand"  # how World.reset puts the body down: one of PLACEMENTS
    pitch_deg: float = 0.0  # root orientation for "ground"/"seat": +90 lies prone, -90 supine
    roll_deg: float = 0.0  # (3D) +-90 lies on a side
    # initial horizontal velocity of the whole body (m/s, heading frame: forward, left), e.g. a start "just
    # pushed"; part of the initial state like the posture
    velocity: tuple[float, float] = (0.0, 0.0)
    # height of the surface the character starts on (m): 0 is the floor; e.g. 0.85 on the stairs' top landing
    z: float = 0.0


@dataclasses.dataclass
class PropConfig:
    kind: str  # one of PROPS
    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0


class Character:
    """Index maps of one attached character inside the compiled world model."""

    def __init__(self, model: mujoco.MjModel, name: str, info: CharacterInfo, config: CharacterConfig):
        self.name, self.info, self.config = name, info, config
        self.prefix = f"{name}/"
        pid = lambda kind, n: mujoco.mj_name2id(model, kind, self.prefix + n)  # noqa: E731
        self.root_body = pid(mujoco.mjtObj.mjOBJ_BODY, "pelvis")
        self.body_ids = np.array([pid(mujoco.mjtObj.mjOBJ_BODY, b) for b in info.bodies])
        self.body_names = info.bodies
        self.body_index = {b: i for i, b in enumerate(info.bodies)}
        jids = [pid(mujoco.mjtObj.mjOBJ_JOINT, j) for j in info.hinges]
        self.hinge_qadr = model.jnt_qposadr[jids].copy()
        self.hinge_dadr = model.jnt_dofadr[jids].copy()
        root_j = [pid(mujoco.mjtObj.mjOBJ_JOINT, j) for j in info.root_joints]
        q0 = model.jnt_qposadr[root_j[0]]
        d0 = model.jnt_dofadr[root_j[0]]
        self.root_qslice = slice(q0, q0 + (7 if not info.planar else 3))
        self.root_dslice = slice(d0, d0 + (6 if not info.planar else 3))
        # all qpos/dof addresses of the character (root first)
        self.qadr = np.concatenate([np.arange(self.root_qslice.start, self.root_qslice.stop), self.hinge_qadr])
        self.dadr = np.concatenate([np.arange(self.root_dslice.start, self.root_dslice.stop), self.hinge_dadr])
        self.actuator_ids = np.array([pid(mujoco.mjtObj.mjOBJ_ACTUATOR, j) for j in info.hinges])
        assert np.all(np.diff(self.actuator_ids) == 1), "actuators of a character must be contiguous"
        self.act_slice = slice(int(self.actuator_ids[0]), int(self.actuator_ids[-1]) + 1)
        self.foot_geoms = {s: np.array([pid(mujoco.mjtObj.mjOBJ_GEOM, g) for g in gs])
                           for s, gs in info.foot_geoms.items()}
        self.torso_body = pid(mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.head_body = pid(mujoco.mjtObj.mjOBJ_BODY, "head")
        self.foot_bodies = {s: pid(mujoco.mjtObj.mjOBJ_BODY, f"foot_{s}") for s in ("l", "r")}
        self.com_sensor = model.sensor_adr[pid(mujoco.mjtObj.mjOBJ_SENSOR, "com")]
        self.com_vel_sensor = model.sensor_adr[pid(mujoco.mjtObj.mjOBJ_SENSOR, "com_vel")]
        self.mass = float(model.body_subtreemass[self.root_body])
        own = set(int(b) for b in self.body_ids)
        self.collision_geoms = np.array([g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in own
                                         and model.geom_contype[g] != 0])
        seat_bodies = {self.root_body} | {pid(mujoco.mjtObj.mjOBJ_BODY, f"thigh_{s}") for s in ("l", "r")}
        self.seat_geoms = np.array([g for g in self.collision_geoms if int(model.geom_bodyid[g]) in seat_bodies])
        self.torque_limit_hi = info.torque_hi
        self.torque_limit_lo = info.torque_lo

    @property
    def nu(self) -> int:
        return self.info.nu


def check_friction(mu: float) -> float:
    """The floor friction coefficient as a float; ``ValueError`` (one line naming the range) if outside
    ``FRICTION_RANGE``."""
    mu = float(mu)
    lo, hi = FRICTION_RANGE
    if not lo <= mu <= hi:  # also rejects NaN
        raise ValueError(f"floor friction {mu:g} is outside the valid range {lo:g}-{hi:g}")
    return mu


def check_floor_contact(name: str) -> str:
    if name not in FLOOR_CONTACTS:
        raise ValueError(f"unknown floor contact {name!r}; valid: {', '.join(FLOOR_CONTACTS)}")
    return name


def torque_velocity_of(c: "CharacterConfig") -> bool:
    """Whether ``c`` gets the torque-velocity limits: its own setting, else its kind's default."""
    return tv_mod.default_for(c.kind) if c.torque_velocity is None else bool(c.torque_velocity)


def default_floor_contact(characters) -> str:
    """The floor contact a world gets when none is named: "damped" when every character defaults to the
    torque-velocity limits (the terminator), else "stiff" (the skeleton's controllers are tuned on it)."""
    kinds = [c.kind for c in characters]
    return DEFAULT_FLOOR_CONTACT if kinds and all(tv_mod.default_for(k) for k in kinds) else "stiff"


def _floor_surface(g, friction: float, contact: str = DEFAULT_FLOOR_CONTACT) -> None:
    """Make ``g`` a floor surface: its friction and contact parameters win every contact."""
    g.friction = [friction, 0.005, 0.0001]
    g.priority = FLOOR_PRIORITY
    solref, solimp = FLOOR_CONTACTS[contact]
    g.solref, g.solimp = list(solref), list(solimp)


def _add_prop(spec: mujoco.MjSpec, prop: PropConfig, index: int, floor_friction: float = GROUND_FRICTION,
              floor_contact: str = DEFAULT_FLOOR_CONTACT) -> None:
    yaw = math.radians(prop.yaw_deg)
    quat = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
    wb = spec.worldbody

    def geom(body, name, size, pos, rgba=(0.55, 0.42, 0.3, 1.0), gtype=mujoco.mjtGeom.mjGEOM_BOX):
        g = body.add_geom(name=name, type=gtype, size=list(size) + [0] * (3 - len(size)), pos=list(pos))
        g.contype, g.conaffinity = BIT_WORLD, COLLIDES_WITH[BIT_WORLD]
        g.friction = [GROUND_FRICTION, 0.005, 0.0001]
        g.solref, g.solimp = list(CONTACT_SOLREF), list(CONTACT_SOLIMP)
        if prop.kind in FLOOR_PROPS:
            _floor_surface(g, floor_friction, floor_contact)
        g.rgba = list(rgba)
        return g

    name = f"{prop.kind}{index}"
    if prop.kind == "chair":  # seat top 0.45 m, seat 0.45 x 0.45 m, backrest behind (-x)
        b = wb.add_body(name=name, pos=[prop.x, prop.y, 0], quat=quat)
        geom(b, f"{name}/seat", [0.22, 0.22, 0.03], [0, 0, 0.42])
        geom(b, f"{name}/back", [0.02, 0.22, 0.25], [-0.22, 0, 0.70])
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            geom(b, f"{name}/leg{i}", [0.02, 0.02, 0.195], [0.2 * sx, 0.2 * sy, 0.195])
    elif prop.kind == "stairs":  # five steps going down in +x, 0.17 m rise, 0.3 m run, top at 0.85 m
        b = wb.add_body(name=name, pos=[prop.x, prop.y, 0], quat=quat)
        rise, run, n = 0.17, 0.30, 5
        geom(b, f"{name}/landing", [0.6, 1.0, rise * n / 2], [-0.6, 0, rise * n / 2])
        for i in range(n - 1):
            h = rise * (n - 1 - i)
            geom(b, f"{name}/step{i}", [run / 2, 1.0, h / 2], [run * (i + 0.5), 0, h / 2])
    elif prop.kind == "ball":  # 5 kg, 0.11 m radius ball resting on the floor
        b = wb.add_body(name=name, pos=[prop.x, prop.y, 0.11])
        b.add_freejoint(name=f"{name}/free")
        g = geom(b, f"{name}/geom", [0.11], [0, 0, 0], rgba=(0.8, 0.1, 0.1, 1), gtype=mujoco.mjtGeom.mjGEOM_SPHERE)
        g.mass = 5.0
    else:
        raise ValueError(f"unknown prop {prop.kind!r}; valid: {', '.join(PROPS)}")


def build_world_spec(characters: list[CharacterConfig], props: list[PropConfig] = (),
                     floor_friction: float = GROUND_FRICTION,
                     floor_contact: str | None = None) -> tuple[mujoco.MjSpec, list[CharacterInfo]]:
    """Assemble floor, light, props and characters into one spec. ``floor_friction`` is the sliding
    friction of every contact with the floor and the stairs, ``floor_contact`` names their contact
    parameters in ``FLOOR_CONTACTS`` (see ``FLOOR_PRIORITY``)."""
    floor_friction = check_friction(floor_friction)
    floor_contact = default_floor_contact(characters) if floor_contact is None else floor_contact
    check_floor_contact(floor_contact)
    names = [c.name for c in characters]
    if len(set(names)) != len(names):
        raise ValueError(f"character names must be unique, got {names}")
    spec = mujoco.MjSpec()
    spec.modelname = "stuntman_world"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.iterations = 50
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET  # instability stops the run
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.visual.quality.shadowsize = 0
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                           rgb1=[0.82, 0.82, 0.80], rgb2=[0.70, 0.70, 0.68])
    mat = spec.add_material(name="grid")
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    mat.texrepeat = [GROUND_HALF_SIZE_M, GROUND_HALF_SIZE_M]
    del tex
    wb = spec.worldbody
    floor = wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                        size=[GROUND_HALF_SIZE_M, GROUND_HALF_SIZE_M, 0.1], material="grid")
    floor.contype, floor.conaffinity = BIT_WORLD, COLLIDES_WITH[BIT_WORLD]
    floor.solref, floor.solimp = list(CONTACT_SOLREF), list(CONTACT_SOLIMP)
    _floor_surface(floor, floor_friction, floor_contact)
    wb.add_light(name="sun", pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0, diffuse=[0.8, 0.8, 0.8])
    for i, p in enumerate(props):
        _add_prop(spec, p, i, floor_friction, floor_contact)
    infos = []
    for c in characters:
        cspec, info = build_character(c.kind, c.height_m, c.mass_kg, c.sex, torque_velocity_of(c),
                                      c.ankle_rom)
        frame = wb.add_frame(pos=[0, 0, 0])
        frame.attach_body(cspec.body("pelvis"), f"{c.name}/", "")
        infos.append(info)
    return spec, infos


class World:
    """Compiled model + data + per-character index maps."""

    def __init__(self, characters: list[CharacterConfig], props: list[PropConfig] = (),
                 floor_friction: float = GROUND_FRICTION, floor_contact: str | None = None):
        self.character_configs = list(characters)
        self.prop_configs = list(props)
        self.floor_friction = check_friction(floor_friction)
        self.floor_contact = check_floor_contact(
            default_floor_contact(characters) if floor_contact is None else floor_contact)
        self.spec, infos = build_world_spec(self.character_configs, self.prop_configs, self.floor_friction,
                                            self.floor_contact)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.characters = [Character(self.model, c.name, info, c)
                           for c, info in zip(self.character_configs, infos)]

    def character(self, name: str) -> Character:
        for c in self.characters:
            if c.name == name:
                return c
        raise KeyError(f"unknown character {name!r}; valid: {', '.join(c.name for c in self.characters)}")

    def to_xml(self) -> str:
        return self.spec.to_xml()

    # --- initial state (the only state writes a run ever makes) -------------------------------------
    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Put every character in its initial state (see ``CharacterConfig.placement``)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        rng = rng if rng is not None else np.random.default_rng(0)
        for ch in self.characters:
            cfg = ch.config
            if cfg.placement not in PLACEMENTS:
                raise ValueError(f"unknown placement {cfg.placement!r}; valid: {', '.join(PLACEMENTS)}")
            q = ch.info.pose_vector(cfg.pose)
            if cfg.joint_noise_rad > 0:
                noise = rng.uniform(-cfg.joint_noise_rad, cfg.joint_noise_rad, size=q.shape)
                # the legs get mirrored noise so both feet stay at one height (both on the floor at t=0)
                for i, n in enumerate(ch.info.hinges):
                    if n.endswith("_r") and n.split("_")[0] in LEG_JOINT_PREFIXES:
                        noise[i] = noise[ch.info.hinges.index(n[:-2] + "_l")]
                q = np.clip(q + noise, ch.info.range_rad[:, 0], ch.info.range_rad[:, 1])
            d.qpos[ch.hinge_qadr] = q
            yaw, pitch, roll = (math.radians(a) for a in (cfg.yaw_deg, cfg.pitch_deg, cfg.roll_deg))
            if ch.info.planar:
                d.qpos[ch.root_qslice] = [cfg.x, 0.0, pitch]
            else:
                quat = np.zeros(4)
                mujoco.mju_euler2Quat(quat, np.array([roll, pitch, yaw]), "XYZ")  # extrinsic x, y, z
                d.qpos[ch.root_qslice] = [cfg.x, cfg.y, 0.0, *quat]
        mujoco.mj_kinematics(m, d)
        standing = [ch for ch in self.characters if ch.config.placement == "stand"]
        for _ in range(3):  # level the soles: cancel each foot's pitch (and roll) with its ankle joints
            for ch in standing:
                for side in ("l", "r"):
                    R = d.xmat[ch.foot_bodies[side]].reshape(3, 3)
                    pitch = math.asin(max(-1.0, min(1.0, R[2, 0])))  # > 0: toes up
                    d.qpos[ch.hinge_qadr[ch.info.hinges.index(f"ankle_dorsiflexion_{side}")]] -= pitch
                    if not ch.info.planar:
                        roll = math.asin(max(-1.0, min(1.0, R[2, 1])))  # sole tilt about the foot long axis
                        j = ch.info.hinges.index(f"ankle_inversion_{side}")
                        axis_x = m.jnt_axis[m.dof_jntid[ch.hinge_dadr[j]]][0]
                        d.qpos[ch.hinge_qadr[j]] -= roll * axis_x
            mujoco.mj_kinematics(m, d)
        for ch in self.characters:
            zadr = ch.root_qslice.start + (1 if ch.info.planar else 2)
            if ch.config.placement == "stand":  # lowest foot sphere just touches the floor
                geoms = np.concatenate(list(ch.foot_geoms.values()))
                lift = -(np.min(d.geom_xpos[geoms, 2] - m.geom_size[geoms, 0]) + INITIAL_FOOT_PENETRATION_M)
            else:  # lowest collision geom on the floor; for "seat" the pelvis and thighs on the chair seat
                lift = -(_lowest_point(m, d, ch.collision_geoms) + INITIAL_FOOT_PENETRATION_M)
                if ch.config.placement == "seat":
                    seat = _chair_seat_height(self)
                    lift = max(lift, seat - _lowest_point(m, d, ch.seat_geoms) - INITIAL_FOOT_PENETRATION_M)
            d.qpos[zadr] += lift + ch.config.z
            vf, vl = ch.config.velocity
            if vf or vl:
                yaw = math.radians(ch.config.yaw_deg)
                vx, vy = vf * math.cos(yaw) - vl * math.sin(yaw), vf * math.sin(yaw) + vl * math.cos(yaw)
                d.qvel[ch.root_dslice.start] = vx
                if not ch.info.planar:
                    d.qvel[ch.root_dslice.start + 1] = vy
        mujoco.mj_forward(m, d)


def _lowest_point(m: mujoco.MjModel, d: mujoco.MjData, geoms: np.ndarray) -> float:
    """Lowest world z over sphere, capsule and box geoms (exact for these shapes)."""
    low = math.inf
    for g in geoms:
        z = d.geom_xpos[g, 2]
        size = m.geom_size[g]
        R = d.geom_xmat[g]  # row-major; row 2 holds the z components of the local axes
        t = m.geom_type[g]
        if t == mujoco.mjtGeom.mjGEOM_SPHERE:
            zl = z - size[0]
        elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
            zl = z - abs(R[8]) * size[1] - size[0]
        elif t == mujoco.mjtGeom.mjGEOM_BOX:
            zl = z - abs(R[6]) * size[0] - abs(R[7]) * size[1] - abs(R[8]) * size[2]
        else:
            continue
        low = min(low, zl)
    return low


def _chair_seat_height(world: "World") -> float:
    m = world.model
    gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "chair0/seat")
    if gid < 0:
        raise ValueError("placement 'seat' needs a chair prop (PropConfig('chair'))")
    return float(world.data.geom_xpos[gid, 2] + m.geom_size[gid, 2])
