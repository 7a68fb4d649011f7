"""The loads audit: what the body's tissues would have to take, against documented human tolerances.

``Loads(world, n_chunks)`` steps the physics for the run loop (``step(n)`` replaces ``mj_step(m, d, n)``)
and samples, for every character:

* **contact force by body part** (N, reported in body weights): the net force of every contact the body
  has (the linear part of ``cfrc_ext`` from ``mj_rnePostConstraint``, less ``xfrc_applied``: what MuJoCo's
  ``contact`` sensor with ``reduce="netforce"`` reads, to the last bit in the scenarios compared), averaged
  over 10 ms;
* **joint-stop torques** per hinge: the force of the joint-limit constraints (``efc_force`` of the limit
  rows, as the ``jointlimitfrc`` sensor reads it), against the joint's strength in the direction the stop
  pushes;
* **joint speed, torque and power** per hinge (actuator torque, plus the torque-velocity damping where
  ``control.actuation`` applies it), at the 100 Hz samples, against strength, ``w_max`` and peak power;
* **neck loads**: the stop moments of ``neck_flexion`` and ``head_flexion`` in flexion and extension, and
  the axial force the trunk transmits to the head (``cfrc_int`` of the head along its long axis; sampled
  in the chunks stepped at the physics rate, i.e. in impacts);
* **head impacts**, only while the head body touches something, at the physics rate: the head's proper
  acceleration (what an accelerometer reads: the COM acceleration from successive 2 ms velocities, less
  gravity), its peak in g, HIC(15 ms) and the head's speed just before the contact.

Cost. Most chunks (``RECORD_DT_S``, 5 physics steps) are stepped in one ``mj_step`` call and sampled once
at their end (one ``mj_rnePostConstraint`` + a few array operations; no model sensors, which MuJoCo would
evaluate at every step: the instantaneous force there stands for the 10 ms average, which it equals for
quasi-static loads). A chunk is stepped one physics step at a time
and sampled after every step (true 10 ms moving averages, head accelerations at the physics rate) only
when an impact is under way or about to start: some body part takes more than ``REFINE_FORCE_BW`` body
weights and its load changed by more than ``REFINE_CHANGE_BW`` since the last sample, or some collision geom moves towards the floor (or a static prop's top)
faster than ``REFINE_APPROACH_MPS`` and is within ``REFINE_HORIZON_S`` of reaching it (its bounding
sphere's lowest point). Head contacts that start in a chunk that was not refined are counted
(``head_contacts_unresolved``), not guessed. Nothing here writes to the model or the state.

Tolerances (``TOLERANCES``; sources beside each): exceeding one is an *exceedance*, named in the report.
They do not enter ``audit.clean``, which keeps meaning "no assist".
"""

from __future__ import annotations

import dataclasses
import math
import time

import mujoco
import numpy as np

from stuntman.sim.constants import GRAVITY
from stuntman.sim.databuf import DataView

G = GRAVITY  # m/s2 (sim.constants)
REFINE_FORCE_BW = 1.0  # a body part above this load that changed by more than REFINE_CHANGE_BW since the
REFINE_CHANGE_BW = 0.5  # last sample (an impact under way, not a sustained load): physics rate
REFINE_APPROACH_MPS = 0.5  # approach speed (down, towards a surface) that can make an impact worth resolving
REFINE_HORIZON_S = 0.02  # ... when the surface is this close in time (plus REFINE_MARGIN_M)
REFINE_MARGIN_M = 0.02
HEAD_MOVING_MPS = 0.5  # a head in contact and moving this fast keeps the stepping at the physics rate
AVERAGE_WINDOW_S = 0.01  # contact forces are averaged over this window
HIC_WINDOW_S = 0.015


@dataclasses.dataclass(frozen=True)
class Tolerance:
    limit: float
    unit: str
    kind: str  # "injury" (a documented injury threshold) or "typical_max" (the upper end of normal activity)
    source: str


TOLERANCES: dict[str, Tolerance] = {
    "neck_flexion_moment": Tolerance(310.0, "N m", "injury",
        "Nij critical intercept, flexion, Hybrid III 50th male: Eppinger et al., 'Development of improved "
        "injury criteria for the assessment of advanced automotive restraint systems II', NHTSA, 1999/2000"),
    "neck_extension_moment": Tolerance(135.0, "N m", "injury", "Nij critical intercept, extension (Eppinger et al.)"),
    "neck_tension": Tolerance(6806.0, "N", "injury", "Nij critical intercept, tension (Eppinger et al.)"),
    "neck_compression": Tolerance(6160.0, "N", "injury", "Nij critical intercept, compression (Eppinger et al.)"),
    "head_hic15": Tolerance(700.0, "", "injury", "HIC(15 ms) limit of FMVSS 208 (US 49 CFR 571.208)"),
    "head_peak_acceleration": Tolerance(80.0, "g", "injury",
        "peak linear head acceleration at which concussion risk rises (about 80-100 g; the lower end: "
        "shared/reference/human-motion.md)"),
    "wrist_force": Tolerance(2000.0, "N", "injury",
        "distal radius fracture loads in cadaver tests, roughly 2-4 kN (the lower end; e.g. Frykman, Acta "
        "Orthop. Scand. Suppl. 108, 1967; dynamic impacts on the isolated distal radius: 2.1 +- 1.2 kN, "
        "Burkhart, Andrews and Dunning, J. Orthop. Res. 30:885-892, 2012). Checked on each hand and each forearm "
        "(WRIST_BODIES): a strike on the distal forearm loads the same radius"),
    "landing_force": Tolerance(6.0, "BW", "typical_max",
        "per foot: drop landings from 0.5-0.6 m give about 3-6 body weights at the feet (the upper end; "
        "shared/reference/human-motion.md)"),
}

NECK_JOINTS = ("neck_flexion", "head_flexion")
# the bodies checked against "wrist_force", per character kind: each one's own contact force (10 ms average)
WRIST_BODIES = {"3d": ("hand", "forearm"), "planar": ("forearm",)}


class _Char:
    """Index maps of one character for the loads audit."""

    def __init__(self, m, ch, body_cols: slice, hinge_cols: slice):
        self.name = ch.name
        self.weight_n = ch.mass * G
        self.body_names = list(ch.body_names)
        self.body_cols = body_cols
        self.hinge_cols = hinge_cols
        self.hinges = list(ch.info.hinges)
        self.lo = np.asarray(ch.info.torque_lo, float)
        self.hi = np.asarray(ch.info.torque_hi, float)
        self.head_body = int(ch.head_body)
        self.head_col = body_cols.start + self.body_names.index("head")
        self.root = int(m.body_rootid[ch.head_body])
        # the bodies whose contact force loads the wrist and distal radius (WRIST_BODIES): the 3D skeleton's
        # hands and forearms, the 2D character's forearm (its hand is merged into it)
        self.wrist_cols = [body_cols.start + self.body_names.index(f"{part}_{s}")
                           for part in WRIST_BODIES["planar" if ch.info.planar else "3d"] for s in ("l", "r")]
        self.foot_cols = [body_cols.start + self.body_names.index(f"foot_{s}") for s in ("l", "r")]
        self.neck_cols = [hinge_cols.start + self.hinges.index(j) for j in NECK_JOINTS if j in self.hinges]
        nu = len(self.hinges)
        tv = getattr(ch.info, "tv_damping", None)  # torque-velocity damping (control.actuation), N m s / rad
        self.tv_damping = np.zeros(nu) if tv is None else np.asarray(tv, float)
        w_max = getattr(ch.info, "w_max_rad_s", None)
        self.w_max = np.full(nu, np.nan) if w_max is None else np.asarray(w_max, float)


class Loads:
    """Steps the physics for a run loop and audits the loads (see the module docstring)."""

    def __init__(self, world, n_chunks: int, steps_per_chunk: int, clock=time.perf_counter):
        m, d = world.model, world.data
        self._clock = clock  # times mj_step (``mj_step_s``); a benchmark may pass a CPU clock
        self.m, self.d = m, d
        self.dt = float(m.opt.timestep)
        self.n_avg = max(1, int(round(AVERAGE_WINDOW_S / self.dt)))
        self.chunk_dt = steps_per_chunk * self.dt
        self.chars: list[_Char] = []
        bodies, hinge_jnts, b0, h0 = [], [], 0, 0
        for ch in world.characters:
            nb, nh = len(ch.body_ids), ch.nu
            self.chars.append(_Char(m, ch, slice(b0, b0 + nb), slice(h0, h0 + nh)))
            bodies.extend(int(b) for b in ch.body_ids)
            hinge_jnts.extend(int(m.dof_jntid[a]) for a in ch.hinge_dadr)
            b0, h0 = b0 + nb, h0 + nh
        nb_all = len(bodies)
        nh_all = self.nh = len(hinge_jnts)
        w = np.concatenate([np.full(c.body_cols.stop - c.body_cols.start, c.weight_n) for c in self.chars])
        self.weight = w
        self.refine_f = REFINE_FORCE_BW * w  # force thresholds per body (N)
        self._component_thr = float(self.refine_f.min()) / math.sqrt(3.0)  # no component above: no force above
        self.hinge_jnts = np.array(hinge_jnts, dtype=np.intp)
        self.hinge_qadr = m.jnt_qposadr[self.hinge_jnts]
        self.hinge_dadr = m.jnt_dofadr[self.hinge_jnts]
        self.hinge_mid = m.jnt_range[self.hinge_jnts].mean(axis=1)
        # contact forces: the linear part of cfrc_ext (contacts plus xfrc_applied, once mj_rnePostConstraint
        # has run) less xfrc_applied, for the characters' bodies; one ufunc when they are one block of ids
        self.body_ids = np.array(bodies, dtype=np.intp)
        lo = bodies[0]
        self._block = bodies == list(range(lo, lo + nb_all))
        if self._block:
            self._cfrc_lin, self._xfrc_lin = d.cfrc_ext[lo:lo + nb_all, 3:], d.xfrc_applied[lo:lo + nb_all, :3]
        else:
            self._cfrc_lin, self._xfrc_lin = d.cfrc_ext[:, 3:], d.xfrc_applied[:, :3]
        # joint stops: the limit rows of the constraints (efc rows ne + nf .. ne + nf + nl); the column of each
        # joint id (nh_all: a limited joint that is not a character's hinge, dropped)
        self._jcol = np.full(m.njnt, nh_all, dtype=np.intp)
        self._jcol[self.hinge_jnts] = np.arange(nh_all)
        self._tendon_limits = bool(m.ntendon and np.any(m.tendon_limited))  # limit rows then not all joints
        self.act_ids = np.concatenate([np.asarray(ch.actuator_ids, dtype=np.intp) for ch in world.characters])
        self.head_ids = np.array([c.head_body for c in self.chars], dtype=np.intp)
        self.head_cols = np.array([c.head_col for c in self.chars], dtype=np.intp)
        # collision geoms of every character (one block of geom ids), for the impact look-ahead
        own = set(bodies)
        gids = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in own]
        self.gslice = slice(gids[0], gids[-1] + 1)
        gb = m.geom_bodyid[self.gslice]
        collide = np.array([int(b) in own for b in gb]) & (m.geom_contype[self.gslice] != 0)
        self.rbound = np.where(collide, m.geom_rbound[self.gslice], -np.inf)  # -inf: never "low"
        self._boxes = self._static_tops(m, d, own)
        # views into MjData's fixed buffers, made once (each attribute access would make a new array)
        self._gz = d.geom_xpos[self.gslice, 2]
        self._qpos = d.qpos
        self._z_prev = self._gz.copy()
        self._approach = np.zeros_like(self._z_prev)
        self._approach_thr = REFINE_APPROACH_MPS * self.chunk_dt
        self._v = np.zeros(6)
        self._head_v_prev = [tuple(self._head_velocity(c)) for c in self.chars]
        self._cfrc_int_head = [d.cfrc_int[c.head_body, 3:] for c in self.chars]  # views
        self._xmat_head = [d.xmat[c.head_body] for c in self.chars]
        # series, one row per chunk (the plot, the peaks and their times)
        n = n_chunks + 1
        self.t = np.zeros(n)
        self.f2 = np.zeros((n, nb_all))  # squared contact force (N^2): 10 ms average where refined
        self.force = np.zeros((n, nb_all, 3))  # net contact force per body (N, world), at the chunk's last step
        self._stop_all = np.zeros((n, nh_all + 1))  # + the column of dropped rows
        self.stop = self._stop_all[:, :nh_all]  # N m, force of the joint-limit constraint (max of the chunk where refined)
        self.q = np.zeros((n, nh_all))  # rad, where a stop acts (which stop: the side of the mid-range)
        # joint speeds and actuator torques side by side, gathered by one take per sample from a flat view of
        # MjData's qvel and actuator_force (sim.databuf)
        self._sa = np.zeros((n, 2 * nh_all))
        self.speed = self._sa[:, :nh_all]  # rad/s
        self.act_torque = self._sa[:, nh_all:]  # N m, the actuators' (the muscles')
        view = DataView(d, ("qvel", "actuator_force"))
        self._flat = view.flat
        self._sa_idx = np.array(view.index("qvel", self.hinge_dadr) + view.index("actuator_force", self.act_ids),
                                dtype=np.intp)
        # a plain sample's forces: the linear parts of xfrc_applied and cfrc_ext of the characters' bodies, gathered
        # by one take into one contiguous buffer and subtracted as two flat halves (cheaper than the ufunc on
        # the strided views; the same differences)
        fview = DataView(d, ("xfrc_applied", "cfrc_ext"))
        lin = [6 * b + k for b in bodies for k in range(3)]
        self._fc_flat = fview.flat
        self._fc_idx = np.array(fview.index("xfrc_applied", lin)
                                + fview.index("cfrc_ext", [j + 3 for j in lin]), dtype=np.intp)
        self._fc = np.zeros(6 * nb_all)
        self._fc_x, self._fc_c = self._fc[:3 * nb_all], self._fc[3 * nb_all:]
        self.neck_axial = np.zeros((n, len(self.chars)))  # N, > 0 compression (refined chunks: largest |.|)
        self.refined = np.zeros(n, bool)
        self.i = 0
        self._ring = np.zeros((self.n_avg, nb_all))
        self._ring_k = 0
        self._ring_n = 0
        self._refine = False
        # the last sample's force magnitudes, kept lazily: None (zero: no component above the prefilter),
        # the row of a plain sample (its magnitudes are formed only when a body's force is large), or an array
        self._prev: int | np.ndarray | None = None
        self._n2 = np.zeros(nb_all)
        # squared thresholds, a hair low: the cheap test on squares never misses what the exact one flags
        self._refine_f2 = (self.refine_f * (1.0 - 1e-9)) ** 2
        # one character (or all of one weight): one threshold, compared with the largest square directly
        f2 = self._refine_f2
        self._refine_f2_one = float(f2[0]) if bool(np.all(f2 == f2[0])) else None
        # the first filter of a plain sample: the sum of the squares of every body's force components (one dot
        # product) at most the smallest squared threshold, a further hair low (1e-12, far above the rounding of
        # the sums), means no body's square exceeds its threshold: the test of squares is then skipped
        self._total_f2_thr = float(f2.min()) * (1.0 - 1e-12)
        self._force_flat = self.force.reshape(n, -1)  # a view: each sample's forces as one vector
        self._ftmp = np.zeros((nb_all, 3))  # the refined steps' samples
        self._stop_tmp = np.zeros(nh_all + 1)
        self.refined_steps = 0
        self.triggers = {"force": 0, "approach": 0, "head": 0}  # chunks refined by each rule
        self.mj_step_s = 0.0  # wall time inside mj_step
        self.now = float(d.time)  # the simulation time after the last chunk (s)
        self._impacts: dict[str, list[dict]] = {c.name: [] for c in self.chars}
        self._open: list[dict | None] = [None] * len(self.chars)
        self.unresolved = {c.name: 0 for c in self.chars}
        self._touch_prev = [False] * len(self.chars)
        self._single = self.chars[0] if len(self.chars) == 1 else None  # the plain sample's one-character path

    # --- static surfaces ---------------------------------------------------------------------------
    @staticmethod
    def _static_tops(m, d, own: set) -> np.ndarray | None:
        """(k, 5) rows x_lo, x_hi, y_lo, y_hi, z_top of the static box geoms (props other than the floor)."""
        rows = []
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b in own or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX or not m.geom_contype[g]:
                continue
            if m.body_dofnum[b] > 0 or m.body_weldid[b] != 0:  # moving prop (the ball is a sphere anyway)
                continue
            half = np.abs(d.geom_xmat[g].reshape(3, 3)) @ m.geom_size[g]
            c = d.geom_xpos[g]
            rows.append((c[0] - half[0], c[0] + half[0], c[1] - half[1], c[1] + half[1], c[2] + half[2]))
        return np.array(rows) if rows else None

    def _surface_below(self, xy: np.ndarray) -> np.ndarray:
        h = np.zeros(len(xy))
        if self._boxes is None:
            return h
        bx = self._boxes
        r = np.where(np.isfinite(self.rbound), self.rbound, 0.0)[:, None]
        inside = ((xy[:, :1] >= bx[None, :, 0] - r) & (xy[:, :1] <= bx[None, :, 1] + r)
                  & (xy[:, 1:2] >= bx[None, :, 2] - r) & (xy[:, 1:2] <= bx[None, :, 3] + r))
        tops = np.where(inside, bx[None, :, 4], 0.0)
        return tops.max(axis=1)

    # --- sampling ----------------------------------------------------------------------------------
    def _head_velocity(self, c: _Char) -> np.ndarray:
        """World linear velocity of the head's centre of mass (of the state the last step started from)."""
        mujoco.mj_objectVelocity(self.m, self.d, mujoco.mjtObj.mjOBJ_BODY, c.head_body, self._v, 0)
        return self._v[3:].copy()

    def _forces(self, out: np.ndarray) -> None:
        """The net contact force on every character body in the last step, (bodies, 3) N in the world frame,
        with the sign of MuJoCo's net-force contact sensor (the force the body exerts). Needs
        ``mj_rnePostConstraint`` after the step (cfrc_ext: the contacts' forces plus xfrc_applied)."""
        if self._block:
            np.subtract(self._xfrc_lin, self._cfrc_lin, out=out)
        else:
            np.subtract(self._xfrc_lin[self.body_ids], self._cfrc_lin[self.body_ids], out=out)

    def _stops(self, row: np.ndarray) -> int:
        """The joint-limit constraint forces of the last step (N m, >= 0) into ``row`` (a column per hinge,
        then one for other limits; columns of hinges at no stop are left as they are); returns the number
        of limit constraints."""
        d = self.d
        nl = d.nl
        if nl:
            a = d.ne + d.nf
            ids, f = d.efc_id[a:a + nl], d.efc_force[a:a + nl]
            if self._tendon_limits:  # tendon limits share the block: keep the joints' rows
                joint = d.efc_type[a:a + nl] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT
                ids, f = ids[joint], f[joint]
            row[self._jcol.take(ids)] = f
        return nl

    def _head_touches(self, F3: np.ndarray, c: _Char) -> bool:
        x, y, z = F3[c.head_col].tolist()
        return x != 0.0 or y != 0.0 or z != 0.0

    def _step_sample(self) -> None:
        """After one physics step in a refined chunk: 10 ms moving average, stops, neck, head impacts."""
        m, d = self.m, self.d
        mujoco.mj_rnePostConstraint(m, d)  # cfrc_ext: the contact forces; cfrc_int: the neck's axial force
        slot = self._ring[self._ring_k]
        F3 = self._ftmp
        self._forces(F3)
        np.einsum("ij,ij->i", F3, F3, out=slot)
        np.sqrt(slot, out=slot)
        self._ring_k = (self._ring_k + 1) % self.n_avg
        self._ring_n += 1
        # the 10 ms mean once the ring is full (add.reduce / n: np.mean's value, without its Python dispatch)
        avg = np.add.reduce(self._ring, axis=0) / self.n_avg if self._ring_n >= self.n_avg else slot
        np.maximum(self._chunk_avg, avg, out=self._chunk_avg)
        st = self._stop_tmp
        if self._stops(st):
            np.maximum(self._chunk_stop, st[:self.nh], out=self._chunk_stop)
            st[:] = 0.0
        t = float(d.time) - self.dt  # the state the sample belongs to (before the step's integration)
        for k, c in enumerate(self.chars):
            hf, hx = self._cfrc_int_head[k], self._xmat_head[k]
            f0, f1, f2_ = float(hf[0]), float(hf[1]), float(hf[2])
            z0, z1, z2 = float(hx[2]), float(hx[5]), float(hx[8])
            ax = f0 * z0 + f1 * z1 + f2_ * z2
            if abs(ax) > abs(self._chunk_axial[k]):
                self._chunk_axial[k] = ax
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, c.head_body, self._v, 0)
            vx, vy, vz = float(self._v[3]), float(self._v[4]), float(self._v[5])
            px, py, pz = self._head_v_prev[k]
            ax_, ay_, az_ = (vx - px) / self.dt, (vy - py) / self.dt, (vz - pz) / self.dt + G  # proper acc.
            self._head_v_prev[k] = (vx, vy, vz)
            fh = float(slot[c.head_col])
            ep = self._open[k]
            if fh > 0.0:
                if ep is None:
                    ep = self._open[k] = {"t": round(t, 4), "speed_mps": math.sqrt(vx * vx + vy * vy + vz * vz),
                                          "acc_g": [], "peak_force_n": 0.0}
                ep["acc_g"].append(math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_) / G)
                ep["peak_force_n"] = max(ep["peak_force_n"], fh)
            elif ep is not None:
                self._close(k)
            self._touch_prev[k] = fh > 0.0

    def _close(self, k: int) -> None:
        ep = self._open[k]
        self._open[k] = None
        acc = np.array(ep.pop("acc_g"))
        ep["duration_s"] = round(len(acc) * self.dt, 4)
        ep["peak_g"] = round(float(acc.max()), 2)
        ep["hic15"] = round(hic(acc, self.dt, HIC_WINDOW_S), 1)
        ep["speed_mps"] = round(ep["speed_mps"], 3)
        ep["peak_force_n"] = round(ep["peak_force_n"], 1)
        self._impacts[self.chars[k].name].append(ep)

    def step(self, n: int) -> None:
        """Advance ``n`` physics steps (one chunk) and sample the loads."""
        m, d = self.m, self.d
        i = self.i + 1
        if i == len(self.t):  # more chunks than planned: the last row is sampled again
            i -= 1
            self._stop_all[i] = 0.0
            self._prev = self._magnitudes(self._prev)
        self.i = i
        if self._refine:
            self._chunk_avg = np.zeros(self.f2.shape[1])
            self._chunk_stop = np.zeros(self.nh)
            self._chunk_axial = np.zeros(len(self.chars))
            clock = self._clock
            for _ in range(n):
                t0 = clock()
                mujoco.mj_step(m, d, 1)
                self.mj_step_s += clock() - t0
                self._step_sample()
            self.refined_steps += n
            self.refined[i] = True
            np.multiply(self._chunk_avg, self._chunk_avg, out=self.f2[i])
            f_now = self._ring[(self._ring_k - 1) % self.n_avg]
            self.force[i] = self._ftmp  # the last step's (the plot and the peaks use the 10 ms averages)
            self.stop[i] = self._chunk_stop  # the largest stop forces of the chunk's steps
            self._qpos.take(self.hinge_qadr, out=self.q[i], mode="clip")
            self.neck_axial[i] = self._chunk_axial
            self.now = now = float(d.time)
            self.t[i] = now - self.dt
            self._flat.take(self._sa_idx, out=self._sa[i], mode="clip")  # speed and act_torque
            refine = self._force_rule(f_now)
            self._prev = f_now.copy()
            self._refine = self._look_ahead(refine, [f_now[c.head_col] > 0.0 for c in self.chars])
            return  # (refined[i]: the head velocities are current)
        clock = self._clock
        t0 = clock()
        mujoco.mj_step(m, d, n)
        self.mj_step_s += clock() - t0
        mujoco.mj_rnePostConstraint(m, d)  # cfrc_ext (the neck's axial force: refined chunks only)
        row = self._force_flat[i]  # this sample's forces (bodies, 3) as one vector
        # as _forces: xfrc_applied less cfrc_ext, through the gather buffer (every chunk)
        self._fc_flat.take(self._fc_idx, out=self._fc, mode="clip")
        np.subtract(self._fc_x, self._fc_c, out=row)
        if d.nl and self._stops(self._stop_all[i]):
            self._qpos.take(self.hinge_qadr, out=self.q[i], mode="clip")  # the side of the stop
        self._ring_n = 0
        opened, before = self._open, self._touch_prev
        if self._single is not None:  # one character (most scenarios): no list of touches
            c = self._single
            h = 3 * c.head_col
            x, y, z = row[h:h + 3].tolist()  # as _head_touches, inline (every chunk)
            tk = x != 0.0 or y != 0.0 or z != 0.0
            touch = (tk,)
            if opened[0] is not None:
                self._close(0)
            if tk and not before[0] and self._head_speed(c) > HEAD_MOVING_MPS:
                self.unresolved[c.name] += 1
            before[0] = tk
        else:
            touch = []
            for k, c in enumerate(self.chars):
                h = 3 * c.head_col
                x, y, z = row[h:h + 3].tolist()
                tk = x != 0.0 or y != 0.0 or z != 0.0
                touch.append(tk)
                if opened[k] is not None:
                    self._close(k)
                if tk and not before[k] and self._head_speed(c) > HEAD_MOVING_MPS:
                    self.unresolved[c.name] += 1
                before[k] = tk
            tk = True in touch
        self.now = now = float(d.time)  # (the run loop's sample between chunks reads it here)
        self.t[i] = now - self.dt
        # speed and act_torque (``mode="clip"``: the indices are valid, and the default mode copies through a
        # temporary buffer)
        self._flat.take(self._sa_idx, out=self._sa[i], mode="clip")
        # the force rule of a plain sample: is some body's force above its threshold? (squares, cheap)
        refine = False
        if row.dot(row) > self._total_f2_thr:  # possibly (see _total_f2_thr): the squares per body
            F3 = self.force[i]
            n2 = self._n2
            np.vecdot(F3, F3, out=n2)  # squared magnitudes (only a filter: the exact test decides)
            one = self._refine_f2_one
            if one is None:
                np.subtract(n2, self._refine_f2, out=n2)
            if n2.item(n2.argmax()) > (0.0 if one is None else one):  # yes, possibly: the exact test
                refine = self._force_rule(np.sqrt(np.einsum("ij,ij->i", F3, F3)))
        self._prev = i  # this row's magnitudes, formed if the next sample needs them
        # _look_ahead, inline: the approach of the geoms since the last sample; the rules are consulted only
        # when one of them can trip (the force rule did, a geom approaches fast, or a head touches)
        z, ap = self._gz, self._approach
        np.subtract(self._z_prev, z, out=ap)
        self._z_prev[:] = z  # (np.copyto's Python-level dispatch costs more than the copy)
        approaching = ap.item(ap.argmax()) > self._approach_thr
        if refine or approaching or tk:
            refine = self._decide(refine, approaching, touch)
        self._refine = refine
        if refine and not self.refined[i]:  # velocities the next chunk's accelerations start from
            self._head_v_prev = [tuple(self._head_velocity(c)) for c in self.chars]

    def _head_speed(self, c: _Char) -> float:
        v = self._head_velocity(c)
        return math.sqrt(float(v @ v))

    def _magnitudes(self, prev: int | np.ndarray | None) -> np.ndarray:
        """The force magnitudes of a previous sample (see ``_prev``): zero where no force component of a
        plain sample exceeded the smallest threshold / sqrt(3)."""
        if prev is None:
            return np.zeros(len(self.weight))
        if isinstance(prev, np.ndarray):
            return prev
        F3 = self.force[prev]
        if np.abs(F3).max() > self._component_thr:
            return np.sqrt(np.einsum("ij,ij->i", F3, F3))
        return np.zeros(len(self.weight))

    def _force_rule(self, f_now: np.ndarray) -> bool:
        """Some body part takes more than REFINE_FORCE_BW and its load changed by more than REFINE_CHANGE_BW
        since the last sample."""
        big = f_now > self.refine_f
        if not big.any():
            return False
        f_prev = self._magnitudes(self._prev)
        return bool(np.any(big & (np.abs(f_now - f_prev) > REFINE_CHANGE_BW * self.weight)))

    def _look_ahead(self, refine: bool, touch: list) -> bool:
        """Whether the next chunk must be stepped at the physics rate (an impact under way or coming):
        ``refine``, the force rule's answer for this sample (counted here), or the approach rule, or a head
        that touches (``touch[k]`` for each character) and moves."""
        z, ap = self._gz, self._approach
        np.subtract(self._z_prev, z, out=ap)
        self._z_prev[:] = z  # (np.copyto's Python-level dispatch costs more than the copy)
        return self._decide(refine, ap.item(ap.argmax()) > self._approach_thr, touch)

    def _decide(self, refine: bool, approaching: bool, touch) -> bool:
        """The look-ahead's rules, given the force rule's answer ``refine``, whether some geom approached
        faster than REFINE_APPROACH_MPS since the last sample (``approaching``; ``_approach`` holds each
        geom's approach) and the head touches; the rule that trips is counted in ``triggers``."""
        if refine:
            self.triggers["force"] += 1
        z = self._gz
        if not refine and approaching:
            fast = self._approach > self._approach_thr
            speed = self._approach / self.chunk_dt
            low = z - self.rbound - self._surface_below(self.d.geom_xpos[self.gslice, :2])
            refine = bool(np.any(fast & (low < speed * REFINE_HORIZON_S + REFINE_MARGIN_M)))
            self.triggers["approach"] += refine
        if not refine and True in touch:
            for k, c in enumerate(self.chars):
                if touch[k] and self._head_speed(c) > HEAD_MOVING_MPS:
                    refine = True
                    self.triggers["head"] += 1
                    break
        return refine

    # --- report ------------------------------------------------------------------------------------
    def finish(self) -> None:
        for k in range(len(self.chars)):
            if self._open[k] is not None:
                self._close(k)

    def _derived(self, n: int):
        """Contact forces (N), signed stop torques (N m, what the stop applies: negative at the upper end)
        and neck axial forces (N, > 0 compression) of the first n samples."""
        C = np.nan_to_num(self.force[:n])
        F = np.sqrt(np.einsum("tbj,tbj->tb", C, C))  # the 100 Hz samples ...
        ref = self.refined[:n]
        F[ref] = np.sqrt(np.nan_to_num(self.f2[:n][ref]))  # ... and the 10 ms averages where refined
        S = np.where(self.q[:n] > self.hinge_mid, -1.0, 1.0) * np.nan_to_num(self.stop[:n])  # (q: where a stop acts)
        A = np.nan_to_num(self.neck_axial[:n])
        return F, S, A

    def series(self) -> dict[str, np.ndarray]:
        """The sampled time series (for ``loads.npz`` and the plot)."""
        n = self.i + 1
        F, S, A = self._derived(n)
        out = {"time": self.t[:n], "refined": self.refined[:n]}
        for k, c in enumerate(self.chars):
            out[f"force_bw_{c.name}"] = (F[:, c.body_cols] / c.weight_n).astype(np.float32)
            out[f"stop_nm_{c.name}"] = S[:, c.hinge_cols].astype(np.float32)
            out[f"neck_axial_n_{c.name}"] = A[:, k].astype(np.float32)
            out[f"speed_rad_s_{c.name}"] = self.speed[:n, c.hinge_cols].astype(np.float32)
        return out

    def report(self) -> dict[str, dict]:
        self.finish()
        n = self.i + 1
        t = self.t[:n]
        F_all, S_all, A_all = self._derived(n)
        out = {}
        for k, c in enumerate(self.chars):
            F = F_all[:, c.body_cols]
            S = S_all[:, c.hinge_cols]
            A = A_all[:, k]
            exceed: list[dict] = []

            def flag(load: str, where: str, value: float, when: float, scale: float = 1.0):
                tol = TOLERANCES[load]
                if value > tol.limit * scale:
                    exceed.append({"load": load, "where": where, "value": round(value / scale, 2),
                                   "limit": tol.limit, "unit": tol.unit, "t": round(when, 3)})

            peak_bw = {}
            for j, b in enumerate(c.body_names):
                peak_bw[b] = round(float(F[:, j].max(initial=0.0)) / c.weight_n, 3)
            for col in c.foot_cols:
                j = col - c.body_cols.start
                flag("landing_force", c.body_names[j], float(F[:, j].max(initial=0.0)), float(t[F[:, j].argmax()]),
                     scale=c.weight_n)
            for col in c.wrist_cols:
                j = col - c.body_cols.start
                flag("wrist_force", c.body_names[j], float(F[:, j].max(initial=0.0)), float(t[F[:, j].argmax()]))
            stops, ratios = {}, {}
            for j, h in enumerate(c.hinges):
                pos, neg = float(S[:, j].max(initial=0.0)), float(-S[:, j].min(initial=0.0))
                stops[h] = abs(round(max(pos, neg), 1))
                ratios[h] = abs(round(max(pos / c.hi[j], neg / c.lo[j]), 2))
            neck = {"flexion_moment_nm": 0.0, "extension_moment_nm": 0.0,
                    "tension_n": round(float(-A.min(initial=0.0)), 1),
                    "compression_n": round(float(A.max(initial=0.0)), 1)}
            for col in c.neck_cols:
                j = col - c.hinge_cols.start
                # the upper stop (flexed) pushes negative: that is a flexion load on the neck
                flex, ext = -S[:, j].min(initial=0.0), S[:, j].max(initial=0.0)
                if flex > neck["flexion_moment_nm"]:
                    neck["flexion_moment_nm"] = round(float(flex), 1)
                    flag("neck_flexion_moment", c.hinges[j], float(flex), float(t[S[:, j].argmin()]))
                if ext > neck["extension_moment_nm"]:
                    neck["extension_moment_nm"] = round(float(ext), 1)
                    flag("neck_extension_moment", c.hinges[j], float(ext), float(t[S[:, j].argmax()]))
            flag("neck_tension", "neck", float(-A.min(initial=0.0)), float(t[A.argmin()]) if n else 0.0)
            flag("neck_compression", "neck", float(A.max(initial=0.0)), float(t[A.argmax()]) if n else 0.0)
            impacts = self._impacts[c.name]
            for ep in impacts:
                flag("head_peak_acceleration", "head", ep["peak_g"], ep["t"])
                flag("head_hic15", "head", ep["hic15"], ep["t"])
            W = self.speed[:n, c.hinge_cols]
            T = self.act_torque[:n, c.hinge_cols] - W * c.tv_damping  # the muscles' torque
            P = T * W
            joints = {}
            for j, h in enumerate(c.hinges):
                strength = max(c.lo[j], c.hi[j])
                row = {"peak_speed_rad_s": round(float(np.abs(W[:, j]).max(initial=0.0)), 2),
                       "peak_torque_nm": round(float(np.abs(T[:, j]).max(initial=0.0)), 1),
                       "peak_power_w": round(float(P[:, j].max(initial=0.0)), 1),
                       "strength_nm": round(float(strength), 1)}
                if np.isfinite(c.w_max[j]):
                    row["w_max_rad_s"] = round(float(c.w_max[j]), 2)
                    row["power_limit_w"] = round(float(strength * c.w_max[j] / 4.0), 1)
                joints[h] = row
            jmax = max(joints, key=lambda h: joints[h]["peak_power_w"]) if joints else None
            out[c.name] = {
                "exceedances": exceed,
                "ok": not exceed,
                "contact_peak_bw": peak_bw,
                "joint_stop_peak_nm": stops,
                "joint_stop_ratio_to_strength": ratios,
                "joints": joints,
                "peak_power": {"joint": jmax, "w": joints[jmax]["peak_power_w"] if jmax else 0.0},
                "neck": neck,
                "head_impacts": impacts,
                "head_contacts_unresolved": self.unresolved[c.name],
                "physics_rate_s": round(self.refined_steps * self.dt, 3),
                "physics_rate_triggers": dict(self.triggers),
                "body_weight_n": round(c.weight_n, 1),
                "tolerances": {k2: dataclasses.asdict(v) for k2, v in TOLERANCES.items()},
            }
        return out


def hic(acc_g: np.ndarray, dt: float, window_s: float = HIC_WINDOW_S) -> float:
    """Head injury criterion: max over windows [t1, t2] no longer than ``window_s`` of
    (t2 - t1) (mean acceleration in g over the window)^2.5, for samples ``acc_g`` every ``dt`` seconds."""
    a = np.asarray(acc_g, float)
    if a.size == 0:
        return 0.0
    cum = np.concatenate([[0.0], np.cumsum(a) * dt])
    best = 0.0
    w_max = max(1, int(window_s / dt + 1e-9))  # windows no longer than window_s
    for w in range(1, min(w_max, a.size) + 1):
        T = w * dt
        mean = (cum[w:] - cum[:-w]) / T
        best = max(best, float((T * mean ** 2.5).max()))
    return best
