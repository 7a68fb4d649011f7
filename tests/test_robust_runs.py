"""Run safety (issue 12): commands validated before anything runs, total push load capped, divergence stops
a run cleanly (exit 3, record complete) instead of crashing the engine, strict JSON, a streaming record that
survives SIGTERM and SIGKILL, tolerant readers, limits on duration and --out."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import stuntman
from stuntman.control.commands import MAX_COMMANDS, CommandError, parse_script
from stuntman.scenarios.runner import MAX_DURATION_S, Session
from stuntman.sim.perturb import MAX_TOTAL_PUSH_FORCE_N, Perturbations, Push, peak_push_load
from stuntman.sim.record import (PARTS_DIR, PARTS_INDEX, RecordError, Trajectory, dumps, load_trajectory,
                                 read_events, write_json, write_npz_from_parts)

SEGFAULT_CODES = (-signal.SIGSEGV, 128 + signal.SIGSEGV, -signal.SIGABRT, 128 + signal.SIGABRT)


def cli(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "stuntman.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def cli_here(*args: str) -> SimpleNamespace:
    """The CLI in this process (faster than a subprocess, for checks that end before anything runs)."""
    from typer.testing import CliRunner

    from stuntman.cli import app

    r = CliRunner().invoke(app, list(args))
    assert r.exception is None or isinstance(r.exception, SystemExit), r.output
    return SimpleNamespace(returncode=r.exit_code, stdout=r.stdout, stderr=r.stderr)


def strict_json(text: str):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def assert_one_line_error(p: subprocess.CompletedProcess, *words: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    assert "Traceback" not in p.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


def assert_complete_record(d: Path, status: str) -> dict:
    for name in ("events.jsonl", "summary.json", "trajectory.npz", "model.xml", "timeline.png"):
        assert (d / name).is_file(), name
    summary = strict_json((d / "summary.json").read_text())
    assert summary["status"] == status
    for line in (d / "events.jsonl").read_text().splitlines():
        strict_json(line)
    tr = load_trajectory(d)
    z = np.load(d / "trajectory.npz")
    assert np.array_equal(z["qpos"], tr["qpos"]) and len(tr["time"]) > 0
    assert np.isfinite(tr["qpos"]).all() and np.isfinite(tr["qvel"]).all()
    assert abs(float(tr["time"][-1]) - summary["sim_time"]) < 0.03
    return summary


# --- 1. validation ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("command, words", [
    ("0.5 push 100 nan", ("direction",)),
    ("0.5 push 100 inf", ("direction",)),
    ("0.5 push nan back", ("magnitude",)),
    ("0.5 push 1e400 back", ("magnitude",)),
    ("0.5 push 100 back nan", ("duration",)),
    ("0.5 push 100 back -1", ("duration",)),
    ("0.5 push 100 back 1e9", ("duration", "60")),
    ("0.5 push 20000 back", ("10000",)),
    ("0.5 push 100", ("expected",)),
    ("nan push 100 back", ("non-finite",)),
    ("1e9 push 100 back", ("longest run",)),
])
def test_bad_push_is_refused_before_anything_is_written(tmp_path, command, words):
    out = tmp_path / "run"
    with pytest.raises(CommandError) as e:
        stuntman.run("stand-3d", out=out, commands=[command], duration=0.1)  # 3D: any direction is in its plane
    msg = str(e.value)
    assert "\n" not in msg and all(w in msg for w in words), msg
    assert not out.exists()


def test_bad_throw_is_refused(tmp_path):
    for command in ("0.5 throw nan", "0.5 throw 10 inf", "0.5 throw 10 3 nan", "0.5 throw 100", "0.5 throw 10 0.1",
                    "0.5 throw 10 3 5"):
        with pytest.raises(CommandError, match="throw"):
            stuntman.run("terminator-ball", out=tmp_path / "x", commands=[command], duration=0.1)
    assert not (tmp_path / "x").exists()


def test_push_nan_is_refused_by_the_cli(tmp_path):
    """Before the fix this ran, went unstable and wrote bare NaN into events.jsonl and summary.json."""
    p = cli_here("run", "stand-3d", "--duration", "1", "--command", "0.5 push 100 nan", "--out", str(tmp_path / "r"))
    assert_one_line_error(p, "direction")
    assert not (tmp_path / "r").exists()


def test_overlapping_pushes_are_refused(tmp_path):
    f = tmp_path / "many.txt"
    f.write_text("".join("0.5 push 10000 back 0.2\n" for _ in range(100)))
    p = cli_here("run", "stand-3d", "--duration", "1", "--commands", str(f), "--out", str(tmp_path / "r"))
    assert_one_line_error(p, "overlapping pushes", f"{MAX_TOTAL_PUSH_FORCE_N:g} N")
    assert not (tmp_path / "r").exists()
    # sequential pushes (one ends before the next starts) are fine, overlapping ones that stay under the cap too
    ok = [f"{0.5 + 0.3 * i:g} push 5000 back 0.2" for i in range(3)] + ["0.5 push 40 forward 1.0"]
    Session("stand-2d", commands=ok, duration=0.1, write=False)


def test_peak_push_load():
    assert peak_push_load([(0.0, 1.0, 100.0), (0.5, 1.0, 200.0), (2.0, 1.0, 50.0)]) == (300.0, 0.5)
    assert peak_push_load([(0.0, 1.0, 100.0), (1.0, 1.0, 200.0)])[0] == 200.0  # back to back: not overlapping
    assert peak_push_load([(0.0, 1.0, 100.0), (1.0, 1.0, 200.0)], slack_s=0.02)[0] == 300.0


def test_total_load_guard_in_apply_and_audit_reports_it():
    s = Session("stand-3d", duration=0.1, write=False)
    pert = Perturbations(s.world)
    for _ in range(3):  # unvalidated pushes that would add up to 24 kN
        pert.add_push(Push("c0", 0.0, 8000.0, 180.0, 0.2), heading_rad=0.0)
    pert.apply(0.0)
    root = s.world.character("c0").root_body
    assert np.linalg.norm(pert.expected[root, :3]) == pytest.approx(MAX_TOTAL_PUSH_FORCE_N)
    assert pert.capped == 1 and pert.peak_force_n["c0"] == pytest.approx(MAX_TOTAL_PUSH_FORCE_N)
    r = stuntman.run("stand-3d", duration=2.5, write=False, commands=["2.05 push 50 forward 0.1"])
    audit = r.summary["characters"]["c0"]["audit"]
    assert audit["max_total_perturbation_force_n"] == pytest.approx(130.0)  # the script's 80 N + 50 N
    assert "external_force_outside_perturbations" in audit and audit["clean"]


def test_command_count_limit():
    with pytest.raises(CommandError, match=f"more than {MAX_COMMANDS}"):
        parse_script("".join(f"{i * 1e-3:g} balance\n" for i in range(MAX_COMMANDS + 1)))


# --- 2. divergence ----------------------------------------------------------------------------------------
def test_issue_10kN_push_is_refused_not_a_crash(tmp_path):
    """The issue's reproduction: 10 kN on top of stand-3d's scripted push exceeds the total-load cap."""
    p = cli("run", "stand-3d", "--duration", "6", "--command", "0.5 push 10000 back 5", "--out", str(tmp_path / "r"))
    assert p.returncode not in SEGFAULT_CODES
    assert_one_line_error(p, "overlapping pushes")
    assert not (tmp_path / "r").exists()


def test_push_the_engine_cannot_integrate_ends_unstable_with_the_record(tmp_path):
    """9 kN for 5 s (within every limit) drives the body to hundreds of m/s; before the fix MuJoCo went
    unstable and the process segfaulted (exit 139) with only events.jsonl left."""
    d = tmp_path / "r"
    p = cli("run", "stand-3d", "--duration", "6", "--command", "0.5 push 9000 back 5", "--out", str(d))
    assert p.returncode not in SEGFAULT_CODES, p.stderr[-2000:]
    assert p.returncode == 3, (p.returncode, p.stderr[-2000:])
    assert "unstable" in p.stderr and "Traceback" not in p.stderr
    summary = assert_complete_record(d, "unstable")
    audit = summary["characters"]["c0"]["audit"]
    assert audit["unstable"] and not audit["clean"] and audit["max_total_perturbation_force_n"] == 9000.0
    assert 0.5 < summary["sim_time"] < 6.0


# --- 3. strict JSON ---------------------------------------------------------------------------------------
def test_strict_json_maps_non_finite_to_null_with_a_flag(tmp_path):
    obj = {"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": -math.inf}, "e": np.float64(2.5),
           "f": np.arange(3)}
    text = dumps(obj)
    back = strict_json(text)
    assert back["a"] is None and back["b"] == [1.0, None] and back["c"]["d"] is None
    assert back["e"] == 2.5 and back["f"] == [0, 1, 2]
    assert sorted(back["non_finite"]) == ["/a", "/b/1", "/c/d"]
    write_json(tmp_path / "s.json", {"x": float("nan")})
    assert strict_json((tmp_path / "s.json").read_text()) == {"x": None, "non_finite": ["/x"]}
    assert strict_json(dumps({"x": 1.0})) == {"x": 1.0}  # nothing added when everything is finite


# --- 4. streaming record ----------------------------------------------------------------------------------
def _synthetic(traj: Trajectory, n: int, scores: tuple[list, list]) -> None:
    rng = np.random.default_rng(1)
    for i in range(n):
        row = traj.append(i * 0.01, rng.normal(size=traj.nq), rng.normal(size=traj.nv))
        traj.active["c0"][row] = i % 3
        traj.com["c0"][row] = [i, 0.0, 1.0]
        if i % 10 == 0:
            scores[0].append(i * 0.01)
            scores[1].append([i % 7, 1, 0])


def test_parts_match_memory_and_both_readers(tmp_path):
    names = {"c0": ["a", "b", "c"]}
    mem_scores, disk_scores = ([], []), ([], [])
    mem = Trajectory(4, 3, ["c0"], names, part_samples=7, score_sources={"c0": mem_scores})
    disk = Trajectory(4, 3, ["c0"], names, parts_dir=tmp_path / PARTS_DIR, part_samples=7,
                      score_sources={"c0": disk_scores})
    _synthetic(mem, 101, mem_scores)
    _synthetic(disk, 101, disk_scores)
    assert len(disk_scores[0]) <= 1 + 1  # the supervisor's lists are drained into the parts as they go
    arrays = mem.arrays()
    disk.save(tmp_path / "trajectory.npz")
    assert len((tmp_path / PARTS_DIR / PARTS_INDEX).read_text().splitlines()) == 15
    z = np.load(tmp_path / "trajectory.npz")
    assert z.files == list(arrays)
    for k, v in arrays.items():
        assert np.array_equal(z[k], v) and z[k].dtype == v.dtype, k
    assert arrays["scores_c0"].shape == (11, 3) and arrays["qpos"].shape == (101, 4)
    parts = load_trajectory(tmp_path, 0.2, 0.6, stride=4)
    os.rename(tmp_path / PARTS_DIR, tmp_path / "hidden")
    npz = load_trajectory(tmp_path, 0.2, 0.6, stride=4)
    sel = np.arange(20, 61, 4)
    for k in ("time", "qpos", "qvel", "active_c0", "com_c0"):
        assert np.array_equal(parts[k], arrays[k][sel]) and np.array_equal(npz[k], arrays[k][sel]), k
    for k in ("score_time_c0", "scores_c0"):
        keep = (arrays["score_time_c0"] >= 0.2 - 1e-9) & (arrays["score_time_c0"] <= 0.6 + 1e-9)
        assert np.array_equal(parts[k], arrays[k][keep]) and np.array_equal(npz[k], arrays[k][keep]), k
    assert len(load_trajectory(tmp_path, max_samples=10)["time"]) <= 11
    with pytest.raises(ValueError):
        load_trajectory(tmp_path, 2.0, 1.0)


def test_one_take_samples_equal_appended_ones(tmp_path):
    """``Trajectory.sample`` (qpos, qvel and each character's COM in one take from a flat source, as a run
    records) writes the same parts as ``append`` plus the COM rows, across part boundaries."""
    names = {"c0": ["a", "b", "c"], "c1": ["d"]}
    a = Trajectory(4, 3, ["c0", "c1"], names, parts_dir=tmp_path / "a", part_samples=7)
    b = Trajectory(4, 3, ["c0", "c1"], names, parts_dir=tmp_path / "b", part_samples=7)
    rng = np.random.default_rng(2)
    idx = rng.permutation(40)[:4 + 3 + 6]  # where qpos | qvel | com c0 | com c1 lie in the flat source
    for i in range(23):
        flat = rng.normal(size=40)
        q, v, c0, c1 = flat[idx[:4]], flat[idx[4:7]], flat[idx[7:10]], flat[idx[10:]]
        row = a.append(i * 0.01, q, v)
        a.com["c0"][row], a.com["c1"][row] = c0, c1
        row_b = b.sample(i * 0.01, flat, idx)
        assert row_b == row
        for t in (a, b):
            t.active["c0"][row], t.active["c1"][row] = i % 3, 0
    a.save(tmp_path / "a.npz")
    b.save(tmp_path / "b.npz")
    za, zb = np.load(tmp_path / "a.npz"), np.load(tmp_path / "b.npz")
    assert za.files == zb.files
    for k in za.files:
        assert za[k].dtype == zb[k].dtype and np.array_equal(za[k], zb[k]), k
    assert zb["qvel"].shape == (23, 3) and zb["com_c1"].shape == (23, 3)


def test_damaged_part_is_detected(tmp_path):
    t = Trajectory(2, 2, ["c0"], {"c0": ["a"]}, parts_dir=tmp_path / PARTS_DIR, part_samples=5)
    _synthetic(t, 12, ([], []))
    t.close()
    part = tmp_path / PARTS_DIR / "part_00001.npz"
    raw = bytearray(part.read_bytes())
    raw[-10] ^= 0xFF
    part.write_bytes(bytes(raw))
    with pytest.raises(RecordError, match="damaged"):
        load_trajectory(tmp_path)
    with pytest.raises(RecordError, match="damaged"):
        write_npz_from_parts(tmp_path / PARTS_DIR, tmp_path / "trajectory.npz")


def test_written_run_equals_unwritten_run(tmp_path):
    a = stuntman.run("stand-2d", duration=2.5, write=False)
    b = stuntman.run("stand-2d", duration=2.5, out=tmp_path / "r")
    assert list(b.events) == a.events
    for k, v in a.trajectory.items():
        assert np.array_equal(b.trajectory[k], v), k
    assert (tmp_path / "r" / PARTS_DIR / PARTS_INDEX).is_file()


def _wait_for_parts(d: Path, proc: subprocess.Popen, n: int = 1, timeout_s: float = 90.0) -> None:
    index = d / PARTS_DIR / PARTS_INDEX
    t0 = time.time()
    while time.time() - t0 < timeout_s:
        assert proc.poll() is None, proc.communicate()
        if index.is_file() and len(index.read_bytes().splitlines()) >= n:
            return
        time.sleep(0.1)
    raise AssertionError("no trajectory part appeared")


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_flushes_the_record_and_marks_it_interrupted(tmp_path, sig, code):
    d = tmp_path / "r"
    proc = subprocess.Popen([sys.executable, "-m", "stuntman.cli", "run", "stand-2d", "--duration", "3000",
                             "--out", str(d)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_parts(d, proc)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == code, (proc.returncode, err)
    assert "interrupted" in err and "Traceback" not in err
    summary = assert_complete_record(d, "interrupted")
    assert summary["signal"] == signal.Signals(sig).name and 20.0 <= summary["sim_time"] < 3000


def test_sigkill_leaves_a_readable_prefix(tmp_path):
    d = tmp_path / "r"
    proc = subprocess.Popen([sys.executable, "-m", "stuntman.cli", "run", "stand-2d", "--duration", "3000",
                             "--out", str(d)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for_parts(d, proc, n=1)
    finally:
        proc.kill()
        proc.wait()
    tr = load_trajectory(d)
    assert len(tr["time"]) >= 2000 and np.all(np.diff(tr["time"]) > 0)
    assert np.isfinite(tr["qpos"]).all()
    assert strict_json((d / "summary.json").read_text())["status"] == "running"
    read_events(d / "events.jsonl", warn=None)
    p = cli("view", str(d), "--from", "5", "--to", "10", "--out", str(tmp_path / "v.html"))
    assert p.returncode == 0, p.stderr
    data = (tmp_path / "v.html").read_text()
    assert "stuntman replay" in data


# --- readers of damaged records ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run2d(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec") / "r"
    stuntman.run("stand-2d", duration=2.5, out=d)
    return d


def test_truncated_last_event_line_is_tolerated(run2d, tmp_path):
    import shutil

    d = tmp_path / "r"
    shutil.copytree(run2d, d)
    text = (d / "events.jsonl").read_text()
    full = read_events(d / "events.jsonl")
    (d / "events.jsonl").write_text(text[:-25])  # cut inside the last line
    warnings: list[str] = []
    assert read_events(d / "events.jsonl", warn=warnings.append) == full[:-1]
    assert len(warnings) == 1 and "truncated" in warnings[0]
    for args in (("explain", str(d)), ("view", str(d), "--out", str(tmp_path / "v.html")), ("graph", str(d))):
        p = cli_here(*args)
        assert p.returncode == 0, (args, p.stderr)
        assert "warning:" in p.stderr and "truncated" in p.stderr and "Traceback" not in p.stderr
    lines = text.splitlines()
    (d / "events.jsonl").write_text("\n".join(lines[:1] + ["{not json"] + lines[1:]) + "\n")
    with pytest.raises(RecordError, match="line 2"):
        read_events(d / "events.jsonl")
    p = cli_here("explain", str(d))
    assert_one_line_error(p, "line 2")


def test_view_from_to(run2d, tmp_path):
    from stuntman.render.replay import decode_array, replay_data

    data = replay_data(run2d, t_from=1.0, t_to=2.0)
    ft = decode_array(data["frame_times"])
    assert ft[0] >= 1.0 - 1e-6 and ft[-1] <= 2.0 + 1e-6 and len(ft) > 10
    p = cli_here("view", str(run2d), "--from", "3", "--to", "1", "--out", str(tmp_path / "v.html"))
    assert_one_line_error(p, "before")
    assert not (tmp_path / "v.html").exists()


# --- limits on the CLI ------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["inf", "1e7", "nan", "-1", "0"])
def test_duration_limits(tmp_path, value):
    p = cli_here("run", "stand-2d", "--duration", value, "--out", str(tmp_path / "r"))
    assert_one_line_error(p, "--duration", f"{MAX_DURATION_S:g}")
    assert not (tmp_path / "r").exists()


def test_out_under_proc_or_a_file(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("keep me")
    for out, words in ((Path("/proc/stuntman-run"), ("/proc",)), (f / "run", ("is a file",)),
                       (f / "a" / "b", ("is a file",)), (f, ("exists",))):
        p = cli_here("run", "stand-2d", "--duration", "0.1", "--out", str(out))
        assert_one_line_error(p, *words)
    assert f.read_text() == "keep me"


def test_divergence_check_sees_non_finite_and_exploding_state_and_warnings():
    import mujoco

    from stuntman.sim.audit import MAX_QVEL

    for spoil in ("nan", "huge", "warning"):
        s = Session("stand-2d", duration=0.1, write=False)
        assert not s.audit.diverged()
        if spoil == "nan":
            s.d.qvel[3] = np.nan
        elif spoil == "huge":
            s.d.qvel[2] = 1.5 * MAX_QVEL
        else:
            s.d.warning[int(mujoco.mjtWarning.mjWARN_INERTIA)].number = 1
        assert s.audit.diverged() and s.audit.unstable and s.audit.unstable_reason, spoil
        while s.tick():
            pass
        assert s.status == "unstable"


def test_console_push_that_would_exceed_the_load_cap_is_refused():
    s = Session("stand-3d", duration=1.0, write=False)
    s.submit("push 6000 back 1.0")
    with pytest.raises(CommandError, match="overlapping pushes"):
        s.submit("push 6000 left 0.5")
    s.submit("push 3000 left 0.5")
