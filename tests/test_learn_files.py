"""Damaged inputs and outputs of ``stuntman learn`` (issues 12.5 and 16): a one-line error and exit 2, never a
traceback; chunks verified by size and SHA-256; ``--out`` checked before training; a killed sampler leaves no
worker processes behind."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from stuntman.cli import app
from stuntman.learn.sampling import DatasetError, load, sample

CTRL, KIND = "balance", "terminator2d"
N, CHUNK, SEED = 40, 20, 1
WORKERS_GONE_S = 5.0  # a worker polls its parent every PARENT_POLL_S (0.5 s)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "train"
    sample(CTRL, KIND, N, out, seed=SEED, workers=1, chunk=CHUNK)
    return out


def _copy(dataset: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "copy"
    shutil.copytree(dataset, dst)
    return dst


def _one_error(r, needle: str) -> None:
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr


def _train(*args):
    return CliRunner().invoke(app, ["learn", "train", *map(str, args), "--kernel", "linear"])


def test_train_creates_the_out_folder_and_never_overwrites_without_force(dataset, tmp_path):
    out = tmp_path / "models" / "deeper" / "x.skops"
    r = _train(dataset, "--out", out)
    assert r.exit_code == 0, r.output
    assert out.is_file()
    before = out.read_bytes()
    _one_error(_train(dataset, "--out", out), "already exists; use --force")
    assert out.read_bytes() == before
    r = _train(dataset, "--out", out, "--force")
    assert r.exit_code == 0, r.output
    assert not list(out.parent.glob(".*tmp*"))  # written atomically, no temporary left


@pytest.mark.parametrize("where", ["proc", "under-a-file", "a-directory"])
def test_train_refuses_a_bad_out_before_training(dataset, tmp_path, where):
    if where == "proc":
        out, needle = Path("/proc/stuntman/x.skops"), "pseudo filesystem"
    elif where == "under-a-file":
        (tmp_path / "notes.txt").write_text("mine")
        out, needle = tmp_path / "notes.txt" / "x.skops", "is a file"
    else:
        out, needle = tmp_path, "is a directory"
    r = _train(dataset, "--out", out)
    _one_error(r, needle)
    assert "model written" not in r.stdout and '"accuracy"' not in r.stdout  # refused before the work
    assert (tmp_path / "notes.txt").read_text() == "mine" if where == "under-a-file" else True


def test_a_truncated_dataset_json_is_one_line(dataset, tmp_path):
    d = _copy(dataset, tmp_path)
    text = (d / "dataset.json").read_text()
    (d / "dataset.json").write_text(text[: len(text) // 2])
    with pytest.raises(DatasetError, match="not valid JSON"):
        load(d)
    _one_error(_train(d, "--out", tmp_path / "m.skops"), "dataset.json is not valid JSON")
    r = CliRunner().invoke(app, ["learn", "sample", CTRL, "--n", str(N), "--out", str(d), "--seed", str(SEED),
                                 "--workers", "1", "--chunk", str(CHUNK)])
    _one_error(r, "not valid JSON")
    assert not (tmp_path / "m.skops").exists()


def test_a_truncated_chunk_is_detected_and_remade(dataset, tmp_path):
    d = _copy(dataset, tmp_path)
    chunk = d / "chunk_00001.npz"
    data = chunk.read_bytes()
    chunk.write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match="truncated or damaged"):
        load(d)
    _one_error(_train(d, "--out", tmp_path / "m.skops"), "truncated or damaged")
    r = sample(CTRL, KIND, N, d, seed=SEED, workers=1, chunk=CHUNK)  # the same command remakes it
    assert r.made == CHUNK
    a, b = load(d), load(dataset)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.y, b.y) and not a.warnings


def test_a_chunk_with_a_changed_byte_is_detected(dataset, tmp_path):
    d = _copy(dataset, tmp_path)
    chunk = d / "chunk_00000.npz"
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF
    chunk.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="SHA-256"):
        load(d)


def test_an_old_dataset_without_hashes_says_so_and_resume_adds_them(dataset, tmp_path):
    d = _copy(dataset, tmp_path)
    man = json.loads((d / "dataset.json").read_text())
    del man["chunks"]
    (d / "dataset.json").write_text(json.dumps(man))
    old = load(d)
    assert len(old.warnings) == 1 and "without chunk hashes" in old.warnings[0]
    r = _train(d, "--out", tmp_path / "m.skops")
    assert r.exit_code == 0 and "warning:" in r.stderr and "without chunk hashes" in r.stderr, r.output
    r = sample(CTRL, KIND, N, d, seed=SEED, workers=1, chunk=CHUNK)
    assert r.made == 0  # its intact chunks were checked by reading them, then recorded
    assert not load(d).warnings


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has exited (nobody reaped it yet)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_learn_sample_leaves_no_workers_running(tmp_path):
    cmd = [sys.executable, "-m", "stuntman.cli", "learn", "sample", CTRL, "--n", "400", "--out",
           str(tmp_path / "ds"), "--workers", "2", "--chunk", "5"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=dict(os.environ))
    workers: list[int] = []
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(workers) < 2:
            time.sleep(0.2)
            workers = _children(p.pid)
        assert len(workers) >= 2, "the sampler did not start its workers"
        time.sleep(1.0)  # let them get busy
        assert all(_running(w) for w in workers)
        p.send_signal(signal.SIGKILL)
        p.wait()
        end = time.time() + WORKERS_GONE_S
        while time.time() < end and any(_running(w) for w in workers):
            time.sleep(0.1)
        left = [w for w in workers if _running(w)]
        assert not left, f"workers {left} still running {WORKERS_GONE_S} s after the sampler was killed"
    finally:
        for w in [p.pid] + workers:  # only the processes this test started
            if w != p.pid and not _running(w):
                continue
            try:
                os.kill(w, signal.SIGKILL)
            except OSError:
                pass


@pytest.mark.parametrize("verb", ["sample", "table1"])
@pytest.mark.parametrize("where", ["proc", "under-a-file"])
def test_sample_and_table1_refuse_an_out_they_cannot_create(tmp_path, verb, where):
    (tmp_path / "notes.txt").write_text("mine")
    out = Path("/proc/stuntman-ds") if where == "proc" else tmp_path / "notes.txt" / "ds"
    args = ["learn", "sample", CTRL, "--n", "10", "--out", str(out)] if verb == "sample" else \
        ["learn", "table1", "--out", str(out), "--scale", "0.01"]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and str(out) in lines[0], r.stderr
    assert (tmp_path / "notes.txt").read_text() == "mine"
