"""A self-contained HTML page that replays a run in 3D in the browser (``stuntman view RUN_DIR``).

The page is one file that works offline: the scene (every visible geom of ``model.xml``: floor, props,
the characters' capsules, spheres and boxes, with their sizes and colours), the per-frame world pose of
every moving body (computed here with ``mujoco.mj_kinematics`` from the recorded ``qpos``, at most
``MAX_FPS`` frames per second, float32, base64), the controller segments per character and the events
(pushes, commands, successes, failures, preemptions) are embedded as JSON, and the rendering library is
inlined from ``assets/``. Nothing is fetched over the network.

Rendering library: **three.js** (r187, vendored as ``assets/three.module.min.js`` with its MIT licence
in ``assets/three.LICENSE``; see ``assets/README.md`` for how the file was made). Why three.js: it is the
most widely used WebGL library (hundreds of contributors, a release every month since 2010), MIT
licensed, needs no build step or server (one ES module, imported here from a blob URL made from the
inlined source), and covers exactly what a replay needs -- primitive geometries (capsule, sphere, box,
cylinder, plane), lights and shadows, a perspective camera and ``OrbitControls`` -- on plain WebGL, which
every desktop browser and headless Chromium (SwiftShader) provide. Heavier engines (Babylon.js) or
scene-graph frameworks bring nothing the page needs; hand-written WebGL would be ours to maintain.

The page: a canvas (drag to orbit, wheel to zoom; the camera follows the characters' roots with
exponential smoothing) under the video's sky, each character's trunk in its colour and, with two or more
characters, its name above its head (``render.colors``, as in ``video.mp4``); under the view, per
character, every controller's score and the COM (x, y, z) over time, with a cursor that follows playback
and scrubbing (click or drag a plot to scrub; the plots share the slider's time axis); play/pause, a speed
selector (0.25x..4x), a range input to scrub, under it one band per character coloured by the active
controller (the same colour per controller name as ``timeline.png`` and the plots) with the events marked
(hover for the reason, click to jump there) and a mark per arbitration (``decision``: a click shows the
text ``stuntman explain --t T --character C`` prints for it, computed here with ``stuntman.explain``), the
current time in ``#time`` and each character's active controller in ``#controller-<character>``. A
fragment ``#t=SECONDS`` (or ``#time=SECONDS``) opens the page at that time; pausing or scrubbing writes
the time shown back into the address. ``window.stuntmanReplay`` offers ``seek(t)``, ``state()``,
``explain(i)`` and ``closeExplain()`` for scripts and tests.
"""

from __future__ import annotations

import base64
import json
import math
import re
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.colors import to_hex
from matplotlib.colors import to_rgb as matplotlib_rgb

from stuntman.sim.record import PARTS_DIR, PARTS_INDEX, RecordError, load_trajectory, read_events

from .colors import SKY_HORIZON, SKY_TOP, character_colour, controller_colours
from .timeline import Segment, _controller_colours, controller_segments
from .video import LABEL_ABOVE_M, LABEL_MIN_CHARACTERS, _label_bodies, character_prefixes, character_tint_geoms

MAX_FPS = 60.0  # pose frames per second in the page (the record has 100 Hz)
MAX_FRAMES = 36000  # poses in one page (10 min at 60 fps, ~30 MB for a 3D character): longer runs are decimated
CAMERA_SMOOTHING_S = 0.5  # time constant of the follow camera's exponential filter (as in video.py)
CAMERA_AZIMUTH_DEG = 135.0  # initial view direction, as in video.py (MuJoCo free-camera convention)
CAMERA_ELEVATION_DEG = -15.0
CAMERA_BASE_DISTANCE_M = 4.0
CAMERA_SPREAD_GAIN = 2.5  # extra initial distance per metre of spread between the followed roots
INFINITE_PLANE_HALF_M = 20.0  # half-size drawn for a plane of size 0 (MuJoCo: infinite)
VISIBLE_GROUPS = (0, 1, 2)  # geom groups MuJoCo's viewer shows by default
MARKED_EVENTS = ("push", "command", "success", "failure", "preempt")
DECISION_EVENT = "decision"  # the page's mark for an arbitration (an 'activate' event with scores)
MAX_CURVE_POINTS = 4000  # score samples per character in the page (longer runs are decimated)
MAX_EXPLAINED = 2000  # arbitrations whose explain text is embedded (the first ones, in time order)
DEFAULT_GEOM_RGBA = (0.5, 0.5, 0.5, 1.0)  # MuJoCo's default: a geom with a material shows the material's
RUN_FILES = ("trajectory.npz", "model.xml", "events.jsonl")
ASSETS = "assets"
THREE_ASSET = "three.module.min.js"
TEMPLATE_ASSET = "replay.html"
APP_ASSET = "replay.js"

_GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "box",  # drawn as its local bounding box
}


class RunDirError(FileNotFoundError):
    """The directory is not a run directory (a required record file is missing)."""


def require_run_files(run_dir: str | Path, names: tuple[str, ...] = RUN_FILES) -> Path:
    """``Path(run_dir)`` if it is a directory holding every file in ``names``; else RunDirError."""
    path = Path(run_dir)
    if not path.is_dir():
        why = "it is a file" if path.exists() else "no such directory"
        raise RunDirError(f"{str(path)!r} is not a run directory ({why})")
    missing = [n for n in names if not (path / n).is_file()]
    if missing:
        raise RunDirError(f"{str(path)!r} is not a complete run directory: missing {', '.join(missing)}")
    return path


def _read_events(path: Path) -> list[dict]:
    return read_events(path)  # strict: a truncated last line is dropped with a warning


def _record_files(run_dir: str | Path) -> tuple[str, ...]:
    """The files a replay needs: RUN_FILES, with trajectory.parts/ standing in for trajectory.npz (a
    run still going, or killed)."""
    if (Path(run_dir) / PARTS_DIR / PARTS_INDEX).is_file():
        return tuple(n for n in RUN_FILES if n != "trajectory.npz")
    return RUN_FILES


def _summary(run_dir: Path) -> dict:
    try:
        s = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    except (OSError, ValueError):
        return {}
    return s if isinstance(s, dict) else {}


def _b64(array: np.ndarray) -> dict:
    a = np.ascontiguousarray(array, dtype="<f4")
    return {"dtype": "float32", "shape": list(a.shape), "b64": base64.b64encode(a.tobytes()).decode("ascii")}


def decode_array(entry: dict) -> np.ndarray:
    """Inverse of the page's array encoding (for tests and scripts reading a replay's data)."""
    return np.frombuffer(base64.b64decode(entry["b64"]), dtype="<f4").reshape(entry["shape"])


def _geom_rgba(m: mujoco.MjModel, g: int) -> np.ndarray:
    rgba = np.array(m.geom_rgba[g], dtype=float)
    mat = int(m.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, DEFAULT_GEOM_RGBA):
        rgba = np.array(m.mat_rgba[mat], dtype=float)
    return rgba


def _plane_checker(m: mujoco.MjModel, g: int, half: tuple[float, float]) -> dict | None:
    """Two checker colours and the cell size (m) of a plane whose material has an RGB texture."""
    mat = int(m.geom_matid[g])
    if mat < 0:
        return None
    tex = int(m.mat_texid[mat, int(mujoco.mjtTextureRole.mjTEXROLE_RGB)])
    if tex < 0:
        tex = int(m.mat_texid[mat, 0])
    if tex < 0 or int(m.tex_nchannel[tex]) < 3:
        return None
    h, w, nc = int(m.tex_height[tex]), int(m.tex_width[tex]), int(m.tex_nchannel[tex])
    adr = int(m.tex_adr[tex])
    img = np.asarray(m.tex_data[adr:adr + h * w * nc]).reshape(h, w, nc)[..., :3] / 255.0
    c1, c2 = img[0, 0], img[0, w - 1]  # MuJoCo's builtin checker: quadrants alternate
    tint = np.array(m.mat_rgba[mat][:3], dtype=float)
    repeat = np.maximum(np.array(m.mat_texrepeat[mat], dtype=float), 1e-6)
    if bool(m.mat_texuniform[mat]):
        cell = 0.5 / repeat[0]  # one texture (two cells) per 1/repeat metres
    else:
        cell = 2.0 * half[0] / repeat[0] / 2.0
    return {"colors": [to_hex(np.clip(c1 * tint, 0, 1)), to_hex(np.clip(c2 * tint, 0, 1))],
            "cell": float(cell)}


def scene_geoms(m: mujoco.MjModel) -> list[dict]:
    """Every geom of visual interest: type, size, colour, opacity, its body and its pose in the body.

    Each character's trunk (``video.character_tint_geoms``) has the character's colour, as in videos."""
    tints = {g: character_colour(i) for i, c in enumerate(character_prefixes(m)) for g in character_tint_geoms(m, c)}
    out = []
    for g in range(m.ngeom):
        kind = _GEOM_TYPES.get(int(m.geom_type[g]))
        rgba = _geom_rgba(m, g)
        if g in tints:
            rgba = np.array([*matplotlib_rgb(tints[g]), rgba[3]])
        if kind is None or rgba[3] <= 0.0 or int(m.geom_group[g]) not in VISIBLE_GROUPS:
            continue
        pos = np.array(m.geom_pos[g], dtype=float)
        size = [float(v) for v in m.geom_size[g]]
        entry = {"name": m.geom(g).name, "body": int(m.geom_bodyid[g]), "type": kind,
                 "rgba": [round(float(v), 4) for v in rgba], "color": to_hex(rgba[:3])}
        if kind == "plane":
            half = tuple(v if v > 0 else INFINITE_PLANE_HALF_M for v in size[:2])
            size = [half[0], half[1], size[2]]
            checker = _plane_checker(m, g, half)
            if checker is not None:
                entry["checker"] = checker
        elif int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
            aabb = np.array(m.geom_aabb[g], dtype=float)  # centre (3), half-sizes (3) in the geom frame
            pos = pos + _rotate(np.array(m.geom_quat[g]), aabb[:3])
            size = [float(v) for v in aabb[3:]]
        entry["size"] = [round(v, 6) for v in size]
        entry["pos"] = [round(float(v), 6) for v in pos]
        entry["quat"] = [round(float(v), 6) for v in m.geom_quat[g]]  # w x y z
        out.append(entry)
    return out


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    res = np.zeros(3)
    mujoco.mju_rotVecQuat(res, np.asarray(v, dtype=float), np.asarray(quat, dtype=float))
    return res


def frame_indices(times: np.ndarray, max_fps: float = MAX_FPS) -> np.ndarray:
    """Indices of the recorded samples shown in the page: every k-th so that the rate is <= max_fps,
    always including the last sample."""
    n = len(times)
    if n < 2:
        return np.arange(n)
    dt = float(np.median(np.diff(times)))
    stride = max(1, int(math.ceil((1.0 / dt) / max_fps - 1e-9))) if dt > 0 else 1
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def _followed_bodies(m: mujoco.MjModel, characters: list[str]) -> list[int]:
    """Root bodies of the characters (children of the world named '<character>/...')."""
    roots = []
    for b in range(1, m.nbody):
        if int(m.body_parentid[b]) == 0 and any(m.body(b).name.startswith(f"{c}/") for c in characters):
            roots.append(b)
    if not roots:
        from .video import default_track_bodies

        roots = default_track_bodies(m)
    return roots


def _smooth(times: np.ndarray, values: np.ndarray, tau_s: float) -> np.ndarray:
    out = np.array(values, dtype=float)
    for i in range(1, len(out)):
        a = 1.0 - math.exp(-max(float(times[i] - times[i - 1]), 0.0) / tau_s)
        out[i] = out[i - 1] + a * (values[i] - out[i - 1])
    return out


def _curves(run_dir: Path, characters: list[str], t_from: float | None, t_to: float | None) -> dict:
    """Per character the COM (x, y, z at the page's pose frames) and every controller's score (the 10 Hz
    samples, at most MAX_CURVE_POINTS) for the plots under the 3D view."""
    keys = ["time"] + [f"{k}_{c}" for c in characters for k in ("com", "score_time", "scores", "controllers")]
    try:
        tr = load_trajectory(run_dir, t_from, t_to, keys=keys, max_samples=MAX_FRAMES)
    except (RecordError, ValueError, OSError):
        return {}
    times = np.asarray(tr.get("time", np.zeros(0)), dtype=float)
    idx = frame_indices(times) if times.size else np.zeros(0, dtype=int)
    out = {}
    for c in characters:
        entry: dict = {}
        com = tr.get(f"com_{c}")
        if com is not None and len(com) == times.size and times.size:
            entry["com_time"] = _b64(times[idx])
            entry["com"] = _b64(np.asarray(com, dtype=float)[idx])
        st, sc, names = tr.get(f"score_time_{c}"), tr.get(f"scores_{c}"), tr.get(f"controllers_{c}")
        if st is not None and sc is not None and names is not None and len(st):
            st = np.asarray(st, dtype=float)
            sc = np.asarray(sc, dtype=float).reshape(len(st), -1)
            keep = np.arange(0, len(st), max(1, int(math.ceil(len(st) / MAX_CURVE_POINTS))))
            entry["score_time"] = _b64(st[keep])
            entry["scores"] = _b64(sc[keep])
            entry["controllers"] = [str(n) for n in names]
        out[c] = entry
    return out


def _character_colours(m: mujoco.MjModel, characters: list[str]) -> dict[str, str]:
    """Each character's colour by its index in the model (as the trunk colours of scene_geoms and videos)."""
    in_model = character_prefixes(m)
    extra = [c for c in characters if c not in in_model]
    return {c: character_colour(in_model.index(c) if c in in_model else len(in_model) + extra.index(c))
            for c in characters}


def _explained(run_dir: Path) -> list[dict]:
    """The record's arbitrations with the text ``stuntman explain --t T --character C`` prints for each
    (computed with ``stuntman.explain``; an arbitration it cannot explain gets no text)."""
    from stuntman import explain

    try:
        found = explain.decisions(run_dir)
    except (explain.ExplainError, OSError, ValueError):
        return []
    found = sorted(found, key=lambda e: float(e.get("t", 0.0)))[:MAX_EXPLAINED]
    trees_cache: dict = {}
    out = []
    for e in found:
        key = (e.get("character"), tuple(e.get("scores") or ()))
        try:
            if key not in trees_cache:
                trees_cache[key] = explain.condition_trees(run_dir, e)
            text = explain.explain_text(e, trees_cache[key], explain.failure_before(run_dir, e))
        except (KeyError, TypeError, ValueError, explain.ExplainError):
            text = ""
        out.append({"t": float(e["t"]), "character": str(e.get("character")), "event": DECISION_EVENT,
                    "controller": e.get("controller"), "reason": str(e.get("reason") or ""), "explain": text})
    return out


def replay_data(run_dir: str | Path, t_from: float | None = None, t_to: float | None = None) -> dict:
    """Everything the page shows, as a JSON-able dict (arrays base64 float32). ``t_from``/``t_to`` (s):
    only the poses in that range; a long run is decimated to at most ``MAX_FRAMES`` poses."""
    run_dir = require_run_files(run_dir, _record_files(run_dir))
    try:
        traj = load_trajectory(run_dir, t_from, t_to, keys=("time", "qpos", "characters"), max_samples=MAX_FRAMES)
    except RecordError as e:
        raise RunDirError(str(e)) from None
    m = mujoco.MjModel.from_xml_path(str(run_dir / "model.xml"))
    d = mujoco.MjData(m)
    events = _read_events(run_dir / "events.jsonl")
    summary = _summary(run_dir)
    times = np.asarray(traj.get("time", np.zeros(0)), dtype=float)
    qpos = np.asarray(traj.get("qpos", np.zeros((0, 0))), dtype=float)
    if times.size == 0 and (t_from is not None or t_to is not None):
        raise RunDirError(f"{str(run_dir)!r}: no recorded samples between --from {t_from} and --to {t_to}")
    if times.size == 0 or qpos.shape != (times.size, m.nq):
        raise RunDirError(f"{str(run_dir)!r}: trajectory.npz does not match model.xml "
                          f"(qpos {qpos.shape}, model nq {m.nq}, {times.size} samples)")
    characters = [str(c) for c in traj["characters"]] if "characters" in traj else []
    st = summary.get("sim_time")
    sim_time = float(st) if isinstance(st, (int, float)) and math.isfinite(st) else float(times[-1])

    geoms = scene_geoms(m)
    drawn = sorted({g["body"] for g in geoms})
    moving = [b for b in drawn if int(m.body_weldid[b]) != 0]
    static = [b for b in drawn if int(m.body_weldid[b]) == 0]
    roots = _followed_bodies(m, characters)

    idx = frame_indices(times)
    poses = np.zeros((len(idx), len(moving), 7))
    follow = np.zeros((len(idx), 3))
    for k, i in enumerate(idx):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        poses[k, :, :3] = d.xpos[moving]
        poses[k, :, 3:] = d.xquat[moving]
        follow[k] = d.xpos[roots].mean(axis=0) if roots else m.stat.center
    mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)
    static_poses = {str(b): [float(v) for v in np.concatenate([d.xpos[b], d.xquat[b]])] for b in static}
    frame_times = times[idx]
    follow = _smooth(frame_times, follow, CAMERA_SMOOTHING_S)

    d.qpos[:] = qpos[0]
    mujoco.mj_kinematics(m, d)
    spread = float(np.max(np.linalg.norm(d.xpos[roots] - d.xpos[roots].mean(axis=0), axis=1))) if roots else 0.0

    segments: dict[str, list[Segment]] = controller_segments(events, sim_time)
    for c in characters:
        segments.setdefault(c, [])
    curves = _curves(run_dir, characters, t_from, t_to)
    pool = [n for c in curves.values() for n in c.get("controllers", [])]
    colours = {**_controller_colours(segments), **controller_colours(pool)}
    marks = [{"t": float(e["t"]), "character": str(e.get("character")), "event": e["event"],
              "controller": e.get("controller"), "reason": str(e.get("reason") or "")}
             for e in events if e.get("event") in MARKED_EVENTS and "t" in e]
    decisions = _explained(run_dir)
    order = list(segments)
    label_bodies = _label_bodies(m, order) if len(order) >= LABEL_MIN_CHARACTERS else {}
    return {
        "scenario": summary.get("scenario", ""), "seed": summary.get("seed"), "status": summary.get("status", ""),
        "run_dir": run_dir.name, "duration": round(max(sim_time, float(frame_times[-1])), 6),
        "characters": list(segments),
        "segments": {c: [[float(a), float(b), n] for a, b, n in segs] for c, segs in segments.items()},
        "colors": colours, "events": marks, "decisions": decisions, "curves": curves,
        "character_colors": _character_colours(m, order),
        "labels": {c: moving.index(b) for c, b in label_bodies.items() if b in moving},
        "label_above_m": LABEL_ABOVE_M, "sky": {"top": SKY_TOP, "horizon": SKY_HORIZON},
        "geoms": geoms, "bodies": {"moving": moving, "static": static_poses,
                                   "names": {str(b): m.body(b).name for b in drawn}},
        "frame_times": _b64(frame_times), "poses": _b64(poses), "follow": _b64(follow),
        "camera": {"azimuth_deg": CAMERA_AZIMUTH_DEG, "elevation_deg": CAMERA_ELEVATION_DEG,
                   "distance": CAMERA_BASE_DISTANCE_M + CAMERA_SPREAD_GAIN * spread},
    }


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(ASSETS, name).read_text(encoding="utf-8")


def _json_for_script(obj) -> str:
    """JSON that can sit inside a <script> element: every '<' escaped (no '</script' or '<!--')."""
    return json.dumps(obj, separators=(",", ":")).replace("<", "\\u003c")


def _inlinable(name: str) -> str:
    text = _asset(name)
    if "</script" in text.lower() or "<!--" in text:
        raise RuntimeError(f"{name} contains '</script' or '<!--' and cannot be inlined in a <script>")
    return text


def write_replay(run_dir: str | Path, out_html: str | Path | None = None, t_from: float | None = None,
                 t_to: float | None = None) -> Path:
    """Write the replay page of ``run_dir`` (default ``RUN_DIR/replay.html``) and return its path.

    Raises RunDirError (a FileNotFoundError) when ``run_dir`` lacks trajectory.npz, model.xml or
    events.jsonl, or when the trajectory does not fit the model.
    """
    data = replay_data(run_dir, t_from, t_to)
    run_dir = Path(run_dir)
    out = Path(out_html) if out_html is not None else run_dir / "replay.html"
    title = f"stuntman replay: {data['scenario'] or run_dir.name}" + (
        f" (seed {data['seed']})" if data["seed"] is not None else "")
    parts = {
        "TITLE": title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"),
        "DATA": _json_for_script(data),
        "THREE": _inlinable(THREE_ASSET),
        "APP": _inlinable(APP_ASSET),
    }
    html = re.sub(r"\{\{(TITLE|DATA|THREE|APP)\}\}", lambda mt: parts[mt.group(1)], _asset(TEMPLATE_ASSET))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    return out
