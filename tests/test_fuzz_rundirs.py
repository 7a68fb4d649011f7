"""Property-based fuzzing of damaged run directories (issue 12): `stuntman view`, `explain` and `graph`
on a record with truncated, flipped, deleted or replaced files end with exit 0 (what is left is readable)
or a one-line error and exit 2, never a traceback; they never write outside the run directory."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import stuntman
from stuntman.cli import app
from stuntman.sim.record import PARTS_DIR, RecordError, load_trajectory

FILES = ["events.jsonl", "summary.json", "model.xml", "trajectory.npz", f"{PARTS_DIR}/index.jsonl",
         f"{PARTS_DIR}/meta.json", f"{PARTS_DIR}/part_00000.npz"]
JSON_VALUES = ["[]", "null", "5", '"text"', '{"characters": [1]}', '{"characters": {"c0": 5}}',
               '{"sim_time": "x", "status": 5}', '{"sim_time": -1e308}', '{"format": "stuntman-trajectory-parts"}',
               '{"t": 0, "event": "activate", "controller": null, "scores": {}}',
               '{"t": 1.0, "event": "activate", "character": "c0", "controller": "x", "scores": {"x": 1}}',
               '{"part": 0, "file": "part_00000.npz", "samples": 5, "first": 0, "bytes": 1, "sha256": "0"}']
DAMAGE = st.tuples(
    st.sampled_from(FILES),
    st.sampled_from(["truncate", "flip", "delete", "garbage", "append", "json"]),
    st.floats(0.0, 1.0),
    st.one_of(st.binary(min_size=1, max_size=40), st.sampled_from(JSON_VALUES).map(str.encode)),
)


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzzrec") / "run"
    stuntman.run("stand-2d", duration=2.5, out=d)
    return d


def _damage(d: Path, damage) -> None:
    for name, op, where, data in damage:
        p = d / name
        if not p.is_file():
            continue
        raw = p.read_bytes()
        at = int(where * len(raw))
        if op == "truncate":
            p.write_bytes(raw[:at])
        elif op == "flip" and raw:
            b = bytearray(raw)
            b[min(at, len(b) - 1)] ^= data[0] or 0xFF
            p.write_bytes(bytes(b))
        elif op == "delete":
            p.unlink()
        elif op == "garbage":
            p.write_bytes(data)
        elif op == "append":
            p.write_bytes(raw + data)
        elif op == "json":  # valid JSON of the wrong shape: the whole file, or an extra line
            p.write_bytes(data if p.suffix != ".jsonl" or where < 0.5 else raw + data + b"\n")


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                HealthCheck.too_slow])
@given(damage=st.lists(DAMAGE, min_size=1, max_size=3))
def test_damaged_run_dirs_give_exit_0_or_a_one_line_error(record, damage):
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "run"
        shutil.copytree(record, d)
        _damage(d, damage)
        before = sorted(p.name for p in Path(tmp).iterdir())
        runner = CliRunner()
        for args in (["explain", str(d)], ["view", str(d), "--from", "1"], ["graph", str(d)]):
            r = runner.invoke(app, args)
            assert r.exception is None or isinstance(r.exception, SystemExit), (args, damage, r.output)
            assert r.exit_code in (0, 2), (args, damage, r.exit_code, r.output)
            if r.exit_code == 2:
                errors = [ln for ln in r.output.splitlines() if ln.startswith("error: ")]
                assert len(errors) == 1, (args, r.output)
        assert sorted(p.name for p in Path(tmp).iterdir()) == before  # nothing written beside the run
        try:
            tr = load_trajectory(d, t_from=0.5, stride=3)
        except RecordError:
            pass
        else:
            assert all(len(v) >= 0 for v in tr.values())
