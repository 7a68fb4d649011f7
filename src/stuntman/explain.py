"""``stuntman explain``: why the supervisor chose what it chose (read from a run record).

``explain(run_dir, t, character)`` finds the arbitration nearest to ``t`` (an error if ``t`` lies outside
the run) and shows every controller's score and pre-conditions with their AND/OR structure: the logged
value of each named check, groups marked by how they combine (an OR group holds when one part holds).
The structure comes from the controllers' code (``Condition.tree``, through the registry, for the
character's kind as recorded in summary.json); the values only from the record. A decision taken "after
failure of X" names the check that failed (X's ``failure`` event).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from stuntman.sim.record import RecordError, read_events

END_TOLERANCE_S = 1e-6


class ExplainError(ValueError):
    pass


def _events(run_dir: str | Path) -> list[dict]:
    path = Path(run_dir) / "events.jsonl"
    if not path.is_file():
        raise ExplainError(f"{run_dir} is not a run directory (no events.jsonl)")
    try:
        return read_events(path)  # a truncated last line (a killed run) is dropped with a warning
    except RecordError as e:
        raise ExplainError(str(e)) from None


def _summary(run_dir: str | Path) -> dict:
    path = Path(run_dir) / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return summary if isinstance(summary, dict) else {}  # a damaged record: read as no summary


def decisions(run_dir: str | Path) -> list[dict]:
    return [e for e in _events(run_dir) if e["event"] == "activate" and e.get("scores")]


def run_span(run_dir: str | Path) -> tuple[float, float]:
    """(start, end) of the recorded run in simulated seconds: 0 to summary.json's ``sim_time`` (or, without
    a summary, the last event's time)."""
    end = _summary(run_dir).get("sim_time")
    if not isinstance(end, (int, float)):
        times = [e["t"] for e in _events(run_dir)]
        end = max(times) if times else 0.0
    return 0.0, float(end)


def nearest(run_dir: str | Path, t: float | None, character: str | None = None) -> dict:
    ds = decisions(run_dir)
    if character is not None:
        chars = sorted({e["character"] for e in ds})
        if character not in chars:
            raise ExplainError(f"unknown character {character!r}; valid: {', '.join(chars)}")
        ds = [e for e in ds if e["character"] == character]
    if not ds:
        raise ExplainError(f"{run_dir} records no arbitration")
    if t is None:
        return ds[-1]
    start, end = run_span(run_dir)
    if not math.isfinite(t) or t < start - END_TOLERANCE_S or t > end + END_TOLERANCE_S:
        raise ExplainError(f"--t {t:g} s is outside the run, which lasts from {start:g} to {end:g} s")
    return min(ds, key=lambda e: (abs(e["t"] - t), e["t"]))


def condition_trees(run_dir: str | Path, e: dict) -> dict[str, dict]:
    """Each pool controller's pre-condition tree (``Condition.tree``) for the decision's character, from
    the registry; controllers that cannot be found (an uninstalled plugin) are left out."""
    kind = ((_summary(run_dir).get("characters") or {}).get(e["character"]) or {}).get("kind")
    if kind is None:
        return {}
    from stuntman.controllers import registry as creg
    from stuntman.describe import character_info

    trees = {}
    for name in e["scores"]:
        try:
            trees[name] = creg.get_class(name, kind)(character_info(kind)).pre.tree()
        except Exception:  # noqa: BLE001 - the flat listing from the record still explains it
            continue
    return trees


def failure_before(run_dir: str | Path, e: dict) -> dict | None:
    """The ``failure`` event a decision "after failure of X" followed (same character, same tick)."""
    marker = "after failure of "
    if marker not in e.get("reason", ""):
        return None
    name = e["reason"].split(marker, 1)[1].split(";", 1)[0].strip()
    for f in _events(run_dir):
        if f["event"] == "failure" and f["character"] == e["character"] and f["controller"] == name \
                and abs(f["t"] - e["t"]) < END_TOLERANCE_S:
            return f
    return None


def explain(run_dir: str | Path, t: float | None = None, character: str | None = None) -> str:
    """The text ``stuntman explain`` prints for the arbitration nearest to ``t``."""
    e = nearest(run_dir, t, character)
    return explain_text(e, condition_trees(run_dir, e), failure_before(run_dir, e))


def _condition_lines(tree: dict | None, values: dict[str, bool]) -> list[str]:
    from stuntman.describe import tree_lines

    pad = "      "
    if tree is None:
        return [f"{pad}  [{'held' if ok else 'FAILED'}] {label}" for label, ok in values.items()]
    lines = [pad + ln for ln in tree_lines(tree, indent="  ", values=values)]
    shown = set()

    def leaves(node):
        if node.get("op") in ("all", "any"):
            for p in node["parts"]:
                leaves(p)
        else:
            shown.add(node["label"])
    leaves(tree)
    lines += [f"{pad}  [{'held' if ok else 'FAILED'}] {label}  (not in the code's conditions)"
              for label, ok in values.items() if label not in shown]
    return lines


def explain_text(e: dict, trees: dict[str, dict] | None = None, failure: dict | None = None) -> str:
    """Scores, conditions (structured where ``trees`` has the controller's pre-condition tree, else the
    flat logged list) and why the winner won; ``failure`` is the failure event the decision followed."""
    trees = trees or {}
    scores = e["scores"]
    winner = e["controller"]
    lines = [f"t = {e['t']:.2f} s, character {e['character']}: activated {winner!r} ({e['reason']})"]
    ranked = sorted(scores.items(), key=lambda kv: -kv[1])
    conds = e.get("conditions") or {}
    for name, sc in ranked:
        mark = "->" if name == winner else "  "
        lines.append(f" {mark} {name:<16} score {sc:>3}")
        if conds.get(name):
            lines += _condition_lines(trees.get(name), conds[name])
    others = [v for k, v in scores.items() if k != winner]
    best_other = max(others) if others else 0
    if scores.get(winner, 0) > best_other:
        why = f"{winner} won with the highest score ({scores[winner]} > {best_other})"
    elif scores.get(winner, 0) == best_other and best_other > 0:
        why = f"{winner} tied at {best_other} and comes first in the pool order"
    elif "fallback" in e["reason"]:
        why = "no controller scored above 0, so the fallback took over"
    else:
        why = f"{winner} was chosen: {e['reason']}"
    if "excluded" in e["reason"] or "after failure" in e["reason"]:
        why += " (the controller that had just failed was excluded)"
        if failure is not None:
            why += f"; {failure['controller']} failed at t = {failure['t']:.2f} s: {failure['reason']}"
    probs = e.get("success_probabilities")
    if probs:  # arbitration by predicted success (stuntman.control.supervisor.rank_by_success)
        lines.append("predicted success (calibrated, same goal):")
        for name, p in probs.items():
            lines.append(f" {'->' if name == winner else '  '} {name:<16} "
                         + ("unknown (no model or outside its sampled domain)" if p is None else f"P = {p:.3f}"))
        if all(p is not None for p in probs.values()):
            why = (f"{winner} has the highest predicted success among {', '.join(probs)} "
                   f"(P = {probs[winner]:.3f}), which serve the same goal")
        else:
            why += "; a success probability was unknown, so the integer scores decided"
    lines.append("why: " + why)
    return "\n".join(lines)
