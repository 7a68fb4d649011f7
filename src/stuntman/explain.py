"""``stuntman explain``: why the supervisor chose what it chose (read from a run record only)."""

from __future__ import annotations

from pathlib import Path

from stuntman.sim.record import read_events


class ExplainError(ValueError):
    pass


def decisions(run_dir: str | Path) -> list[dict]:
    path = Path(run_dir) / "events.jsonl"
    if not path.is_file():
        raise ExplainError(f"{run_dir} is not a run directory (no events.jsonl)")
    return [e for e in read_events(path) if e["event"] == "activate" and e.get("scores")]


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
    return min(ds, key=lambda e: (abs(e["t"] - t), e["t"]))


def explain_text(e: dict) -> str:
    scores = e["scores"]
    winner = e["controller"]
    lines = [f"t = {e['t']:.2f} s, character {e['character']}: activated {winner!r} ({e['reason']})"]
    ranked = sorted(scores.items(), key=lambda kv: -kv[1])
    conds = e.get("conditions") or {}
    for name, sc in ranked:
        mark = "->" if name == winner else "  "
        lines.append(f" {mark} {name:<16} score {sc:>3}")
        for label, ok in (conds.get(name) or {}).items():
            lines.append(f"        [{'held' if ok else 'FAILED'}] {label}")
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
    lines.append("why: " + why)
    return "\n".join(lines)
