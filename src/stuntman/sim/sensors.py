"""Shared sensor values, computed once per control tick for every character (paper section 5.1.3).

Controllers never see ``MjData``: they read a ``Sensors`` object whose arrays are read-only views. The
suite fills them from the model in one pass: contacts are scanned once for all characters.

Values (world frame, SI units):
    t                      simulation time (s)
    q, qd                  hinge angles (rad) and rates (rad/s), actuator order
    root_pos, heading      pelvis position (m) and heading yaw (rad; 0 for the planar character)
    com, com_vel, com_acc  centre of mass, its velocity and (low-pass filtered) acceleration
    support                CCW convex hull [(x, y), ...] of the foot contact points in the ground plane (with
                           FOOT_CONTACT_TOLERANCE_M for the spheres of a foot in contact); for the
                           planar character the support *interval* (lo, hi) along x is ``support_interval``
    com_speed, com_acc_norm  |com_vel| and |com_acc| (in the plane for the planar character)
    com_in_support         whether the COM's vertical projection is inside the support
    support_margin         signed distance (m) of that projection to the support boundary (+ inside)
    omega0                 the inverted pendulum's natural frequency sqrt(g / com_z) (1/s; com_z at least
                           CAPTURE_MIN_COM_HEIGHT_M)
    capture_point          (x, y) of the instantaneous capture point com + com_vel / omega0 (m)
    capture_margin         the same signed distance for the capture point
    body_contact           (nbody,) bool: the body touches the ground, a static prop or another character
    object_contact         names of the bodies touching a loose object (a thrown ball) this tick
    foot_contact           {"l": bool, "r": bool}
    hand_contact           {"l": bool, "r": bool}: the hand geom itself touches the environment
    contact_points         {body name: [[x, y, z], ...]}: where each body touches the environment
    ankle_pos              {"l": [x, y, z], "r": [x, y, z]}: the ankle joints in the world
    root_pitch, root_pitch_rate  planar character only: the pelvis pitch (rad, + forward, wrapped to [-pi, pi]) and its rate
    airborne_time          seconds since a foot last touched the ground (0 while one does)
    trunk_up, trunk_fwd    the torso's long (up) and anterior axes in the world frame
    trunk_tilt             angle of the torso's long axis from vertical (rad)
    orientation            "upright", "supine", "prone", "side" or "inverted"
    head_height, pelvis_height (m); ankle_mid: midpoint of the two ankle joints
    posture_deviation(pose, joints)  mean |q - q_pose| over the named joints (rad), cached per tick
    props                  the scene's props (``PropInfo``: kind, position, chair seat height and front edge)
    others                 the other characters' ``Sensors``; ``others_in_the_way(clearance_m)`` (on demand)
                           those touching this one or with a body COM within ``clearance_m`` of one of its own
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from stuntman.sim.constants import GRAVITY  # noqa: F401 (also imported from here)
from stuntman.sim.databuf import DataView
from stuntman.sim.geometry import convex_hull, hull_edges, interval_signed_distance, signed_distance
from stuntman.sim.world import Character, World  # noqa: F401

COM_ACC_FILTER_S = 0.05  # time constant of the low-pass filter on the finite-difference COM acceleration
UPRIGHT_TILT_RAD = math.radians(45.0)  # torso within this of vertical -> "upright"
LYING_FACE_COS = 0.5  # |anterior axis . z| above this -> supine / prone
STANDING_TILT_RAD = math.radians(20.0)
STANDING_PELVIS_FRAC = 0.85  # of the standing pelvis height
STANDING_COM_SPEED = 0.3  # m/s
LYING_PELVIS_FRAC = 0.35  # a horizontal trunk held this low by limbs on the ground counts as lying
AT_REST_COM_SPEED = 0.05  # m/s
AT_REST_JOINT_SPEED = 0.3  # rad/s, mean |qd|
# A foot sphere within this distance of the surface under its own foot (the plane of one of that foot's
# contacts) counts toward the support polygon, so the polygon does not flicker when a heel or toe rises
# by a fraction of a millimetre. It only widens the polygon of a foot that is already in contact.
FOOT_CONTACT_TOLERANCE_M = 0.003
CAPTURE_MIN_COM_HEIGHT_M = 0.05  # omega0 uses the COM height, at least this (a body on the floor)
LOOSE_OBJECT = -2  # owner code of geoms on free props (balls): they strike, they do not support


def _mean(x: np.ndarray) -> float:
    """``float(np.mean(x))`` of a 1-D float array, bit for bit (the same pairwise sum, then one division),
    without ``np.mean``'s Python-level dispatch (a few microseconds per call)."""
    return float(np.add.reduce(x) / len(x))


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class Sensors:
    """Sensor values of one character. Updated in place by ``SensorSuite.update``; the support-polygon
    values are derived on first use in a tick and cached until the next update."""

    def __init__(self, world: World, ch: Character, buffers: dict[str, np.ndarray] | None = None):
        self.character = ch
        self.info = ch.info
        self.planar = ch.info.planar
        self.floor_friction = float(world.floor_friction)  # of the compiled world; constant during a run
        self.t = 0.0
        self.props: tuple = ()
        # private buffers written by the suite (``buffers``: views of the suite's gather buffers for "q",
        # "qd", "com", "com_vel", "root_pos"); controllers get read-only views of them
        b = buffers or {}
        self._q, self._qd = b.get("q", np.zeros(ch.nu)), b.get("qd", np.zeros(ch.nu))
        self._root_pos, self._com, self._com_vel = (b.get(k, np.zeros(3)) for k in ("root_pos", "com", "com_vel"))
        self._com_acc = np.zeros(3)
        self._ankle_mid = np.zeros(3)
        self.q, self.qd = _readonly(self._q), _readonly(self._qd)
        self.root_pos, self.com = _readonly(self._root_pos), _readonly(self._com)
        self.com_vel, self.com_acc = _readonly(self._com_vel), _readonly(self._com_acc)
        self.ankle_mid = _readonly(self._ankle_mid)
        self.heading = 0.0
        self.com_speed = 0.0
        self.com_acc_norm = 0.0
        self._foot_pts: list[tuple[float, float]] = []
        self._support = None
        self._edges = None  # hull_edges(support), shared by the two margins
        # the last convex hull computed, its foot points and its edge table (None until computed): reused
        # while the foot points stay exactly the same (feet planted; about a third of the ticks of stand-3d)
        self._hull: list = []
        self._hull_pts: list | None = None
        self._hull_edges = None
        self._support_margin = None
        self._capture_margin = None
        self._omega0 = None
        self._capture_point = None
        self._at_rest = None
        self._cx = self._cy = self._cz = self._vx = self._vy = 0.0  # com, com_vel as Python floats
        self._body_contact = np.zeros(len(ch.body_ids), dtype=bool)
        self.body_contact = _readonly(self._body_contact)
        self._contact_bodies: list[int] = []  # the bodies set in _body_contact (in touch order)
        self.foot_contact = {"l": False, "r": False}
        self._trunk_R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        self.trunk_tilt = 0.0
        self.orientation = "upright"
        self.head_height = 0.0
        self.pelvis_height = 0.0
        self._posture_cache: dict = {}
        self._pose_cache: dict = {}
        self._foot_body_idx = {s: ch.body_index[f"foot_{s}"] for s in ("l", "r")}
        self._has_prev = False
        self._non_foot_contact = False
        self.object_contact: tuple[str, ...] = ()
        self.hand_contact = {"l": False, "r": False}
        self._touch_bj: list = []  # this tick's (body index, contact index) of each contact, in contact order
        self._touch_pos: list | None = None  # this tick's contact points (d.contact.pos as lists)
        self._contact_points: dict | None = {}
        self.ankle_pos = {"l": [0.0, 0.0, 0.0], "r": [0.0, 0.0, 0.0]}
        self.root_pitch = 0.0
        self.root_pitch_rate = 0.0
        self.airborne_time = 0.0
        self.others: tuple = ()  # the other characters' Sensors (set once by the suite)
        self._suite = None  # the SensorSuite that fills these (for the on-demand queries)
        self._air_t = 0.0
        self._prev_vel = (0.0, 0.0, 0.0)
        self._acc = (0.0, 0.0, 0.0)  # com_acc as Python floats (the filter's state)
        self._prev_t = 0.0

    # --- support geometry (derived lazily from the foot contacts, cached for the tick) ----------------
    @property
    def support(self) -> list[tuple[float, float]]:
        """CCW convex hull of the foot contact points; for the planar character [(lo, 0), (hi, 0)]."""
        if self._support is None:
            pts = self._foot_pts
            if self.planar:
                xs = [p[0] for p in pts]
                self._support = [(min(xs), 0.0), (max(xs), 0.0)] if pts else []
            elif pts == self._hull_pts and all(x and y for x, y in pts):
                # the very points of the last hull (equal and none zero: equal non-zero floats have the same
                # bits, where 0.0 == -0.0 do not): the same hull, and the same edge table
                self._support, self._edges = self._hull, self._hull_edges
            else:
                self._support = self._hull = convex_hull(pts) if pts else []
                self._hull_pts, self._hull_edges = pts, None
        return self._support

    @property
    def support_interval(self) -> tuple[float, float]:
        """Planar character: (lo, hi) of the foot contacts along x; (inf, -inf) without contact."""
        sup = self.support
        return (sup[0][0], sup[-1][0]) if sup else (math.inf, -math.inf)

    def _margin(self, x: float, y: float) -> float:
        if self.planar:
            lo, hi = self.support_interval
            return interval_signed_distance(lo, hi, x)
        sup = self.support
        if len(sup) < 3:
            return signed_distance(sup, (x, y))
        if self._edges is None:
            self._edges = hull_edges(sup)
            if sup is self._hull:
                self._hull_edges = self._edges
        return signed_distance(sup, (x, y), self._edges)

    @property
    def support_margin(self) -> float:
        if self._support_margin is None:
            self._support_margin = self._margin(self._cx, self._cy)
        return self._support_margin

    @property
    def com_in_support(self) -> bool:
        return self.support_margin > 0.0

    @property
    def omega0(self) -> float:
        """sqrt(g / z) of the linear inverted pendulum (1/s), z the COM height (at least
        ``CAPTURE_MIN_COM_HEIGHT_M``); computed on first use in a tick."""
        w = self._omega0
        if w is None:
            w = self._omega0 = math.sqrt(GRAVITY / max(self._cz, CAPTURE_MIN_COM_HEIGHT_M))
        return w

    @property
    def capture_point(self) -> tuple[float, float]:
        """(x, y) of the instantaneous capture point, com + com_vel / omega0 (m, world frame): where the COM
        of a linear inverted pendulum would come to rest over a point foot. Computed once per tick."""
        cp = self._capture_point
        if cp is None:
            w = self.omega0
            cp = self._capture_point = (self._cx + self._vx / w, self._cy + self._vy / w)
        return cp

    @property
    def capture_margin(self) -> float:
        if self._capture_margin is None:
            cx, cy = self.capture_point
            self._capture_margin = self._margin(cx, cy)
        return self._capture_margin

    @property
    def trunk_up(self) -> np.ndarray:
        R = self._trunk_R
        return np.array([R[2], R[5], R[8]])

    @property
    def trunk_fwd(self) -> np.ndarray:
        R = self._trunk_R
        return np.array([R[0], R[3], R[6]])

    @property
    def feet_on_ground(self) -> bool:
        return self.foot_contact["l"] and self.foot_contact["r"]

    @property
    def non_foot_contact(self) -> bool:
        """A body other than the feet touches the environment."""
        return self._non_foot_contact

    @property
    def standing(self) -> bool:
        """Feet on the ground, COM over the support, trunk within 20 deg of vertical, pelvis near its
        standing height, COM speed small and nothing but the feet touching the environment."""
        return (self.feet_on_ground and self.com_in_support and self.trunk_tilt < STANDING_TILT_RAD
                and self.pelvis_height > STANDING_PELVIS_FRAC * self.info.standing_pelvis_height_m
                and self.com_speed < STANDING_COM_SPEED and not self.non_foot_contact)

    @property
    def at_rest(self) -> bool:
        if self._at_rest is None:
            self._at_rest = (self.com_speed < AT_REST_COM_SPEED
                             and _mean(np.abs(self.qd)) < AT_REST_JOINT_SPEED)
        return self._at_rest

    @property
    def contact_points(self) -> dict[str, list]:
        """{body name: [[x, y, z], ...]}: where each body touches the environment (built on first use in a
        tick from the contacts the update scanned)."""
        cps = self._contact_points
        if cps is None:
            cps = self._contact_points = {}
            names = self.character.body_names
            pos = self._touch_pos
            for b, j in self._touch_bj:
                cps.setdefault(names[b], []).append(pos[j])
        return cps

    @property
    def lying(self) -> bool:
        """Trunk roughly horizontal and on the ground: resting on it, or held just above it by limbs that
        touch it (a body curled on its forearms and thighs, pelvis below ``LYING_PELVIS_FRAC`` of its
        standing height)."""
        if not (self.orientation in ("supine", "prone", "side") and self.trunk_tilt > UPRIGHT_TILT_RAD):
            return False
        idx = self.character.body_index
        if self.body_contact[idx["torso"]] or self.body_contact[idx["pelvis"]]:
            return True
        return (self._non_foot_contact
                and self.pelvis_height < LYING_PELVIS_FRAC * self.info.standing_pelvis_height_m)

    def others_in_the_way(self, clearance_m: float) -> list["Sensors"]:
        """The sensors of the other characters in this one's way: touching it (a contact between their geoms) or
        with a body's centre of mass within ``clearance_m`` of one of this character's body centres of
        mass. Computed on demand from the current MjData (no per-tick cost); ``[]`` without others."""
        if not self.others:
            return []
        suite = self._suite
        d = suite.world.data
        me = suite.sensors.index(self)
        touching = set()
        if d.ncon:
            own = suite.geom_owner[d.contact.geom[:d.ncon]]
            for o0, o1 in own.tolist():
                if o0 == me and o1 >= 0 and o1 != me:
                    touching.add(o1)
                elif o1 == me and o0 >= 0 and o0 != me:
                    touching.add(o0)
        mine = d.xipos[self.character.body_ids]
        out = []
        for o in self.others:
            oi = suite.sensors.index(o)
            if oi not in touching:
                theirs = d.xipos[o.character.body_ids]
                gap = np.sqrt(((mine[:, None, :] - theirs[None, :, :]) ** 2).sum(axis=2)).min()
                if gap >= clearance_m:
                    continue
            out.append(o)
        return out

    def pose(self, name: str) -> np.ndarray:
        v = self._pose_cache.get(name)
        if v is None:
            v = self._pose_cache[name] = self.info.pose_vector(name)
        return v

    def joint_indices(self, joints: tuple[str, ...]) -> np.ndarray:
        key = ("idx",) + tuple(joints)
        v = self._pose_cache.get(key)
        if v is None:
            names = self.info.hinges
            idx = [i for i, n in enumerate(names) if n in joints or n[:-2] in joints]
            if not idx:
                raise KeyError(f"no joint of {self.info.kind} matches {joints}; valid: {', '.join(names)}")
            v = self._pose_cache[key] = np.array(idx)
        return v

    def posture_deviation(self, pose: str, joints: tuple[str, ...]) -> float:
        """Mean absolute deviation (rad) of the named joints from a named pose (Appendix A's posture term;
        the normalisation n is the number of joints)."""
        key = (pose, joints)
        v = self._posture_cache.get(key)
        if v is None:
            idx = self.joint_indices(joints)
            v = self._posture_cache[key] = _mean(np.abs(self.q[idx] - self.pose(pose)[idx]))
        return v

    def as_dict(self) -> dict:
        """JSON-friendly snapshot (for logs and summaries)."""
        return {
            "t": round(self.t, 4), "standing": bool(self.standing), "lying": bool(self.lying),
            "at_rest": bool(self.at_rest), "orientation": self.orientation,
            "head_height": round(self.head_height, 4), "pelvis_height": round(self.pelvis_height, 4),
            "com": [round(float(v), 4) for v in self.com],
            "com_vel": [round(float(v), 4) for v in self.com_vel],
            "com_acc": [round(float(v), 4) for v in self.com_acc],
            "com_in_support": bool(self.com_in_support),
            "support_margin": None if not np.isfinite(self.support_margin) else round(self.support_margin, 4),
            "trunk_tilt_deg": round(math.degrees(self.trunk_tilt), 2),
            "feet_on_ground": bool(self.feet_on_ground),
            "bodies_in_contact": [self.character.body_names[i] for i in np.flatnonzero(self.body_contact)],
            "struck_by_object": list(self.object_contact),
        }


@dataclasses.dataclass(frozen=True)
class PropInfo:
    """A prop as the characters perceive it (static props do not move; the ball's start is given)."""

    kind: str
    x: float
    y: float
    yaw_deg: float
    seat_height_m: float | None = None  # chairs: height of the seat's top surface
    seat_front_x: float | None = None  # chairs: world x of the seat's front edge (chair facing +x)


class SensorSuite:
    """Computes every character's ``Sensors`` from the world, once per control tick."""

    def __init__(self, world: World):
        self.world = world
        m = world.model
        # the gather buffer: the values every update copies from MjData, for all characters at once (each
        # character's private arrays are views of it), filled by one ``take`` from a flat view of MjData
        # (sim.databuf; the positions: _bind):
        # [q | qd | com, com_vel (6 per character) | root, left foot, right foot positions (9) | torso
        # xmat and the root's first two xmat entries (11) | head COM height (1) | planar root pitch, rate]
        nus = [ch.nu for ch in world.characters]
        offs = np.concatenate([[0], np.cumsum(nus)]).astype(int).tolist()
        nc, nq = len(world.characters), offs[-1]
        n_planar = sum(1 for ch in world.characters if ch.info.planar)
        self._sc0 = 2 * nq  # where the values read as Python floats start
        self._gather = np.zeros(2 * nq + 27 * nc + 2 * n_planar)
        self._q_buf, self._qd_buf = self._gather[:nq], self._gather[nq:2 * nq]
        self._sd_buf = self._gather[self._sc0:self._sc0 + 6 * nc]  # com, com_vel per character
        self._xpos_buf = self._gather[self._sc0 + 6 * nc:self._sc0 + 15 * nc]  # root, feet per character
        self._scalars = self._gather[self._sc0:]
        self.sensors = [Sensors(world, ch, {"q": self._q_buf[offs[i]:offs[i + 1]],
                                            "qd": self._qd_buf[offs[i]:offs[i + 1]],
                                            "com": self._sd_buf[6 * i:6 * i + 3],
                                            "com_vel": self._sd_buf[6 * i + 3:6 * i + 6],
                                            "root_pos": self._xpos_buf[9 * i:9 * i + 3]})
                        for i, ch in enumerate(world.characters)]
        props = []
        for i, p in enumerate(world.prop_configs):
            seat_h = front = None
            if p.kind == "chair":
                g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"chair{i}/seat")
                seat_h = float(m.geom_pos[g, 2] + m.geom_size[g, 2])
                front = float(p.x + math.cos(math.radians(p.yaw_deg)) * m.geom_size[g, 0])
            props.append(PropInfo(p.kind, p.x, p.y, p.yaw_deg, seat_h, front))
        for s in self.sensors:
            s.props = tuple(props)
            s.others = tuple(o for o in self.sensors if o is not s)
            s._suite = self
        # geom -> (owner character index or -1, body index within the character)
        self.geom_owner = np.full(m.ngeom, -1, dtype=np.int64)
        self.geom_body = np.full(m.ngeom, -1, dtype=np.int64)
        body_to_local = {}
        for ci, ch in enumerate(world.characters):
            for li, bid in enumerate(ch.body_ids):
                body_to_local[int(bid)] = (ci, li)
        loose = {int(b) for b in range(1, m.nbody) if int(b) not in body_to_local
                 and m.body_jntnum[b] > 0 and m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE}
        for g in range(m.ngeom):
            owner = body_to_local.get(int(m.geom_bodyid[g]))
            if owner is not None:
                self.geom_owner[g], self.geom_body[g] = owner
            elif int(m.geom_bodyid[g]) in loose:
                self.geom_owner[g] = LOOSE_OBJECT  # a free prop such as a thrown ball
        self.foot_side = np.full(m.ngeom, -1, dtype=np.int64)  # 0 left, 1 right
        for ch in world.characters:
            self.foot_side[ch.foot_geoms["l"]] = 0
            self.foot_side[ch.foot_geoms["r"]] = 1
        # per character and foot side: [(sphere geom id, radius)]
        self._foot_spheres = [{0: [(int(g), float(m.geom_size[g, 0])) for g in ch.foot_geoms["l"]],
                               1: [(int(g), float(m.geom_size[g, 0])) for g in ch.foot_geoms["r"]]}
                              for ch in world.characters]
        # plain-list copies: the per-contact loop indexes them with Python ints (faster than numpy)
        self._owner = self.geom_owner.tolist()
        self._body = self.geom_body.tolist()
        self._side = self.foot_side.tolist()
        hand_side = [-1] * m.ngeom  # hand geoms (on the forearm body of the planar character)
        for ch in world.characters:
            for k, side in enumerate(("l", "r")):
                g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{ch.prefix}hand_{side}_geom")
                if g >= 0:
                    hand_side[g] = k
        self._hand_side = hand_side
        # per character, the flat indices of the values the update gathers from each MjData array (one
        # ``take`` per array per tick instead of one wrapper and one conversion per value)
        self._n_foot_spheres = [len(fs[0]) + len(fs[1]) for fs in self._foot_spheres]
        sd_idx, xpos_idx, xmat_idx, xipos_idx, pitch_q, pitch_v = [], [], [], [], [], []
        for ch in world.characters:
            sd_idx += [int(ch.com_sensor) + k for k in range(3)] + [int(ch.com_vel_sensor) + k for k in range(3)]
            for b in (ch.root_body, ch.foot_bodies["l"], ch.foot_bodies["r"]):
                xpos_idx += [3 * int(b) + k for k in range(3)]
            xmat_idx += [9 * int(ch.torso_body) + k for k in range(9)] + [9 * int(ch.root_body), 9 * int(ch.root_body) + 3]
            xipos_idx.append(3 * int(ch.head_body) + 2)
            if ch.info.planar:
                pitch_q.append(ch.root_qslice.start + 2)
                pitch_v.append(ch.root_dslice.start + 2)
        self._sd_idx, self._xpos_idx = np.array(sd_idx), np.array(xpos_idx)
        self._q_idx = np.concatenate([ch.hinge_qadr for ch in world.characters]).astype(np.int64)
        self._qd_idx = np.concatenate([ch.hinge_dadr for ch in world.characters]).astype(np.int64)
        self._xmat_idx, self._xipos_idx = np.array(xmat_idx), np.array(xipos_idx)
        self._pitch_q, self._pitch_v = np.array(pitch_q, dtype=np.int64), np.array(pitch_v, dtype=np.int64)
        self._pairs_key: bytes | None = None  # the contacts' geom pairs _classes was derived from
        self._classes: list[tuple] = []
        self._any_touch = False
        self._bind(world.data)

    def _bind(self, d) -> None:
        """Keep views of the MjData arrays the update reads (their buffers live as long as ``d`` does) and
        the positions of every gathered value in one flat view of them (the layout of ``_gather``)."""
        self._data = d
        self._qpos, self._qvel, self._sensordata = d.qpos, d.qvel, d.sensordata
        self._xpos, self._xmat = d.xpos.reshape(-1), d.xmat.reshape(-1)
        self._xipos, self._geom_xpos = d.xipos.reshape(-1), d.geom_xpos
        view = DataView(d, ("qpos", "qvel", "sensordata", "xpos", "xmat", "xipos"))
        self._flat = view.flat
        self._gather_idx = np.array(
            view.index("qpos", self._q_idx) + view.index("qvel", self._qd_idx) + view.index("sensordata", self._sd_idx)
            + view.index("xpos", self._xpos_idx) + view.index("xmat", self._xmat_idx)
            + view.index("xipos", self._xipos_idx) + view.index("qpos", self._pitch_q)
            + view.index("qvel", self._pitch_v), dtype=np.intp)
        assert len(self._gather_idx) == len(self._gather)

    def _classify(self, pairs: list) -> list[tuple]:
        """Per character, what the geom pairs of this step's contacts (``contact.geom`` as lists) say, in
        contact order: (bodies touching, [(body, contact index)], the contact indices of its foot contacts,
        {foot side: the index of that foot's first contact}, the foot geoms touching, left foot down, right
        foot down, a body other than the feet touching, [left hand, right hand] touching, the names of the
        bodies a loose object touches). Contacts of a character with itself, and of the world with itself,
        are not its contacts; a loose object (a thrown ball) strikes, it does not support. A function of
        the pairs only: ``update`` reuses it while they stay the same. Sets ``_any_touch``."""
        n = len(self.sensors)
        bodies: list[list] = [[] for _ in range(n)]
        touch_bj: list[list] = [[] for _ in range(n)]
        foot_j: list[list] = [[] for _ in range(n)]
        planes_j: list[dict] = [{} for _ in range(n)]
        touching: list[set] = [set() for _ in range(n)]
        flags = [[False, False, False] for _ in range(n)]  # left, right, non-foot
        hands = [[False, False] for _ in range(n)]
        struck: list[set] = [set() for _ in range(n)]
        owner, body, side, hand_side = self._owner, self._body, self._side, self._hand_side
        any_touch = False
        for j, (g0, g1) in enumerate(pairs):
            o0, o1 = owner[g0], owner[g1]
            if o0 == o1:
                continue  # world-world, or a character's self-contact
            if o0 == LOOSE_OBJECT or o1 == LOOSE_OBJECT:  # struck by / holding a loose object
                if o0 >= 0:
                    struck[o0].add(body[g0])
                if o1 >= 0:
                    struck[o1].add(body[g1])
                continue
            any_touch = True
            for o, g in ((o0, g0), (o1, g1)):
                if o < 0:
                    continue
                b, sd = body[g], side[g]
                bodies[o].append(b)
                touch_bj[o].append((b, j))
                if sd < 0:
                    flags[o][2] = True
                else:
                    foot_j[o].append(j)
                    touching[o].add(g)
                    if sd not in planes_j[o]:
                        planes_j[o][sd] = j
                    flags[o][sd] = True
                if hand_side[g] >= 0:
                    hands[o][hand_side[g]] = True
        self._any_touch = any_touch
        names = [ch.body_names for ch in self.world.characters]
        return [(bodies[o], touch_bj[o], foot_j[o], planes_j[o], touching[o], flags[o][0], flags[o][1], flags[o][2],
                 hands[o], tuple(names[o][b] for b in struck[o]) if struck[o] else ()) for o in range(n)]

    def update(self) -> list[Sensors]:
        d = self.world.data
        if d is not self._data:
            self._bind(d)
        t = float(d.time)
        # the contacts: what their geom pairs say is derived once while the pairs stay the same (_classify);
        # the points and normals are read every update
        if d.ncon:
            contact = d.contact
            geom = contact.geom
            key = geom.tobytes()
        else:
            contact, key = None, b""
        if key != self._pairs_key:
            self._classes = self._classify(geom.tolist() if key else [])
            self._pairs_key = key
        classes = self._classes
        pos = contact.pos.tolist() if self._any_touch else None
        # every character's values, one gather from the flat view of MjData (``mode="clip"``: the indices are valid,
        # and the default mode would copy through a temporary buffer), then as Python floats
        self._flat.take(self._gather_idx, out=self._gather, mode="clip")
        vals = self._scalars.tolist()
        nc = len(self.sensors)
        sd, xp, xm = vals[:6 * nc], vals[6 * nc:15 * nc], vals[15 * nc:26 * nc]
        head_z = vals[26 * nc:27 * nc]
        n_planar = (len(vals) - 27 * nc) // 2
        pitch_q, pitch_v = vals[27 * nc:27 * nc + n_planar], vals[27 * nc + n_planar:]
        ip = 0  # index into the planar characters' root pitch values
        frame = None  # d.contact.frame, read only for the contacts that give a foot's plane
        for ci, (ch, s) in enumerate(zip(self.world.characters, self.sensors)):
            s.t = t
            s._posture_cache.clear()
            cx, cy, cz, vx, vy, vz = sd[6 * ci:6 * ci + 6]
            s._cx, s._cy, s._cz, s._vx, s._vy = cx, cy, cz, vx, vy
            planar = s.planar
            s.com_speed = math.sqrt(vx * vx + vz * vz + (0.0 if planar else vy * vy))
            a = s._com_acc
            if not s._has_prev or t < s._prev_t:  # first update (or time went back): no acceleration yet
                a[:] = 0.0
                s._acc = (0.0, 0.0, 0.0)
                s._prev_vel = (vx, vy, vz)
                s._prev_t = t
                s._has_prev = True
            elif t > s._prev_t:  # a repeated update at the same time keeps the previous estimate
                dt = t - s._prev_t
                alpha = dt / (COM_ACC_FILTER_S + dt)
                px, py, pz = s._prev_vel
                a0, a1, a2 = s._acc
                a0 = a0 + alpha * ((vx - px) / dt - a0)
                a1 = a1 + alpha * ((vy - py) / dt - a1)
                a2 = a2 + alpha * ((vz - pz) / dt - a2)
                a[0], a[1], a[2] = a0, a1, a2
                s._acc = (a0, a1, a2)
                s._prev_vel = (vx, vy, vz)
                s._prev_t = t
            ax_, ay_, az_ = s._acc
            s.com_acc_norm = math.sqrt(ax_ * ax_ + az_ * az_ + (0.0 if planar else ay_ * ay_))
            k = 9 * ci
            al, ar = xp[k + 3:k + 6], xp[k + 6:k + 9]
            k = 11 * ci
            R = s._trunk_R = xm[k:k + 9]  # row-major 3x3
            up_z, fwd_z = R[8], R[6]
            s.trunk_tilt = tilt = math.acos(max(-1.0, min(1.0, up_z)))
            if tilt < UPRIGHT_TILT_RAD:
                s.orientation = "upright"
            elif tilt > math.pi - UPRIGHT_TILT_RAD:
                s.orientation = "inverted"
            elif fwd_z > LYING_FACE_COS:
                s.orientation = "supine"
            elif fwd_z < -LYING_FACE_COS:
                s.orientation = "prone"
            else:
                s.orientation = "side"
            if not planar:
                s.heading = math.atan2(xm[k + 10], xm[k + 9])
            s.head_height = head_z[ci]
            s.pelvis_height = xp[9 * ci + 2]
            s.ankle_pos = {"l": al, "r": ar}
            am = s._ankle_mid
            am[0], am[1], am[2] = 0.5 * (al[0] + ar[0]), 0.5 * (al[1] + ar[1]), 0.5 * (al[2] + ar[2])
            if planar:
                s.root_pitch = math.remainder(pitch_q[ip], 2.0 * math.pi)
                s.root_pitch_rate = pitch_v[ip]
                ip += 1
            # contacts between this character and anything else (world, props, other characters)
            bodies, touch_bj, foot_j, planes_j, touching, left, right, non_foot, hands, obj = classes[ci]
            pts: list = [(pos[j][0], pos[j][1]) for j in foot_j]
            planes = {}  # foot side -> (point, upward normal) of one of its contacts
            if planes_j:
                if frame is None:
                    frame = contact.frame  # (the contact list read once per update)
                for side_, j in planes_j.items():  # the contact normal: the first row of the contact's frame
                    fr = frame[j].tolist()
                    planes[side_] = (pos[j], fr[:3] if fr[2] >= 0 else [-fr[0], -fr[1], -fr[2]])
            # a foot sphere within FOOT_CONTACT_TOLERANCE_M of the surface its foot stands on also counts
            if planes and len(touching) < self._n_foot_spheres[ci]:
                gx = self._geom_xpos
                for side_, (p, n) in planes.items():
                    for g, r in self._foot_spheres[ci][side_]:
                        if g in touching:
                            continue
                        c0, c1, c2 = gx[g].tolist()
                        h = (c0 - p[0]) * n[0] + (c1 - p[1]) * n[1] + (c2 - p[2]) * n[2] - r
                        if h < FOOT_CONTACT_TOLERANCE_M:
                            pts.append((c0 - (h + r) * n[0], c1 - (h + r) * n[1]))
            if bodies is not s._contact_bodies and bodies != s._contact_bodies:  # rewrite body_contact only
                # when the touching bodies changed
                bc = s._body_contact
                bc[s._contact_bodies] = False
                bc[bodies] = True
                s._contact_bodies = bodies
            s.foot_contact["l"], s.foot_contact["r"] = left, right
            s._non_foot_contact = non_foot
            # how long neither foot has touched (a hop or a rebound), from the same clock
            s.airborne_time = 0.0 if (left or right) else s.airborne_time + max(0.0, t - s._air_t)
            s._air_t = t
            s._touch_bj, s._touch_pos = touch_bj, pos
            s._contact_points = None  # built from the touches on first use
            s.hand_contact["l"], s.hand_contact["r"] = hands[0], hands[1]
            s.object_contact = obj
            s._foot_pts = pts
            s._support = s._edges = None  # support geometry is derived lazily, at most once per tick
            s._support_margin = s._capture_margin = s._at_rest = s._omega0 = s._capture_point = None
        return self.sensors
