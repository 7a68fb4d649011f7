"""The transition graph of a run, or of many (paper Figs. 3 and 4): controllers as nodes, the observed
transitions between them as edges labelled by their cause and count.

A transition is two consecutive ``activate`` events of the same character. Its cause is the event that
ended the previous controller, the last of these seen between the two activations:

* ``failure`` of the previous controller (its expected performance failed)  -> ``failure``
* ``success`` of the previous controller (its post-conditions held; a holder is later beaten in a
  poll)                                                                         -> ``success``
* ``preempt``, or a ``command`` the supervisor accepted                        -> ``command``

(a ``command`` event that was refused, or that only records its receipt, ends nothing). Should none of
these be logged, the activation's ``reason`` decides ("command ...", "after failure of ...", "after
success of ..." / "poll while ..."), else the cause is ``other``. The first activation of a character
is not a transition; it is counted as that controller's ``initial`` count.

Children of composite controllers log events named ``composite/child``; they are left out of the graph
unless ``include_children=True``, which adds their transitions within each composite.

Drawing uses matplotlib only (no graphviz): nodes on a circle, curved arrows coloured by cause.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch

from .colors import controller_colour
from stuntman.sim.record import read_events

from .replay import require_run_files

CAUSES = ("success", "failure", "command")
OTHER_CAUSE = "other"
CAUSE_COLOURS = {"success": "#1a9e2c", "failure": "#d62728", "command": "#1f5fd6", OTHER_CAUSE: "#7f7f7f"}
CHILD_SEPARATOR = "/"
ACCEPTED_COMMAND = "accepted"

LAYOUT_RADIUS = 1.0
NODE_RADIUS = 0.26
EDGE_RAD_FIRST = 0.22  # arc3 curvature of the first edge between two nodes; each further one adds STEP
EDGE_RAD_STEP = 0.22
LOOP_HALF_ANGLE_RAD = math.radians(35.0)  # where a self-loop leaves and re-enters its node
LOOP_RAD_FIRST = 3.0
LOOP_RAD_STEP = 1.2
LOOP_LABEL_GAP = 0.12  # label this far beyond the loop's apex
FIGURE_SIZE_IN = 7.0
FIGURE_DPI = 110
NODE_FACE = "#f3f1e8"  # legend swatch of "initial controller" (nodes use their controller's colour)
NODE_EDGE = "#333333"
INITIAL_EDGE_WIDTH = 2.8
NODE_EDGE_WIDTH = 1.2
ARROW_STYLE = "-|>"
ARROW_MUTATION = 16
EDGE_WIDTH_MIN, EDGE_WIDTH_GAIN, EDGE_WIDTH_MAX = 1.2, 0.5, 5.0  # line width grows with the count


def _read_events(path: Path) -> list[dict]:
    return read_events(path)  # strict: a truncated last line is dropped with a warning


def _cause_from_reason(reason: str) -> str:
    reason = reason or ""
    if reason.startswith("command"):
        return "command"
    if reason.startswith("after failure"):
        return "failure"
    if reason.startswith("after success") or reason.startswith("poll while"):
        return "success"
    return OTHER_CAUSE


def _streams(events: list[dict], include_children: bool) -> dict[tuple[str, str], list[dict]]:
    """Events per (character, scope): scope '' is the supervisor's pool, 'X' the children of composite X."""
    streams: dict[tuple[str, str], list[dict]] = {}
    for e in events:
        character = str(e.get("character"))
        controller = e.get("controller")
        name = "" if controller is None else str(controller)
        if CHILD_SEPARATOR in name:
            if not include_children:
                continue
            scope = name.rsplit(CHILD_SEPARATOR, 1)[0]
        else:
            scope = ""
        streams.setdefault((character, scope), []).append(e)
    return streams


def transitions(events: list[dict], include_children: bool = False) -> tuple[list[dict], Counter]:
    """The transitions in one run's events, and the count of first activations per controller."""
    out: list[dict] = []
    initial: Counter = Counter()
    for (character, _scope), stream in _streams(events, include_children).items():
        previous, cause = None, None
        for e in sorted(stream, key=lambda ev: float(ev.get("t", 0.0))):
            kind, controller = e.get("event"), e.get("controller")
            if kind == "activate":
                if previous is None:
                    initial[str(controller)] += 1
                else:
                    out.append({"character": character, "t": float(e["t"]), "source": previous,
                                "target": str(controller),
                                "cause": cause or _cause_from_reason(str(e.get("reason", "")))})
                previous, cause = str(controller), None
            elif kind in ("failure", "success") and controller == previous:
                cause = kind
            elif kind == "preempt" or (kind == "command" and
                                       str(e.get("reason", "")).startswith(ACCEPTED_COMMAND)):
                cause = "command"
    return out, initial


def _as_dirs(run_dirs) -> list[Path]:
    if isinstance(run_dirs, (str, os.PathLike)):
        return [Path(run_dirs)]
    return [Path(p) for p in run_dirs]


def transition_graph(run_dirs: str | os.PathLike | Iterable[str | os.PathLike],
                     include_children: bool = False) -> dict:
    """Nodes and cause-labelled, counted edges over one run directory or many.

    Returns ``{"runs": [...], "nodes": [{"name", "activations", "initial"}], "edges": [{"source",
    "target", "cause", "count"}], "transitions": total}``; nodes in order of first appearance, edges
    sorted by source, target and cause. Raises RunDirError (FileNotFoundError) for a directory without
    events.jsonl, ValueError for an empty list.
    """
    dirs = _as_dirs(run_dirs)
    if not dirs:
        raise ValueError("no run directories given")
    order: list[str] = []
    activations: Counter = Counter()
    initial: Counter = Counter()
    edges: Counter = Counter()

    def see(name: str) -> None:
        if name not in order:
            order.append(name)

    for d in dirs:
        events = _read_events(require_run_files(d, ("events.jsonl",)) / "events.jsonl")
        found, first = transitions(events, include_children)
        for name, count in first.items():
            see(name)
            initial[name] += count
            activations[name] += count
        for tr in found:
            see(tr["source"])
            see(tr["target"])
            activations[tr["target"]] += 1
            edges[(tr["source"], tr["target"], tr["cause"])] += 1
    rank = {n: i for i, n in enumerate(order)}
    cause_rank = {c: i for i, c in enumerate(CAUSES + (OTHER_CAUSE,))}
    edge_list = [{"source": s, "target": t, "cause": c, "count": n}
                 for (s, t, c), n in sorted(edges.items(), key=lambda kv: (rank[kv[0][0]], rank[kv[0][1]],
                                                                           cause_rank[kv[0][2]]))]
    return {"runs": [str(d) for d in dirs],
            "nodes": [{"name": n, "activations": activations[n], "initial": initial[n]} for n in order],
            "edges": edge_list, "transitions": sum(edges.values())}


def _layout(names: list[str]) -> dict[str, tuple[float, float]]:
    n = len(names)
    if n == 1:
        return {names[0]: (0.0, 0.0)}
    if n == 2:
        return {names[0]: (-LAYOUT_RADIUS, 0.0), names[1]: (LAYOUT_RADIUS, 0.0)}
    return {name: (LAYOUT_RADIUS * math.cos(math.pi / 2 - 2 * math.pi * i / n),
                   LAYOUT_RADIUS * math.sin(math.pi / 2 - 2 * math.pi * i / n)) for i, name in enumerate(names)}


def _label(edge: dict) -> str:
    return f"{edge['cause']} x{edge['count']}"


def draw_graph(graph: dict, out_stem: str | os.PathLike) -> tuple[Path, Path]:
    """Draw ``graph`` (from :func:`transition_graph`) to ``<out_stem>.svg`` and ``<out_stem>.png``.

    Nodes sit on a circle (two side by side, one alone), filled with the controller's colour (as on the
    timeline, plots, video and replay page), initial controllers with a bold outline; each
    edge is a curved arrow in its cause's colour, thicker with its count, labelled "cause xN";
    parallel edges and opposite directions bend apart; a transition back to the same controller is a
    loop outside its node. Uses a standalone Agg figure (no pyplot state, nothing left open).
    """
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    svg, png = Path(f"{stem}.svg"), Path(f"{stem}.png")
    names = [n["name"] for n in graph["nodes"]]
    pos = _layout(names)

    figure = Figure(figsize=(FIGURE_SIZE_IN, FIGURE_SIZE_IN * (0.62 if len(names) == 2 else 0.9)), dpi=FIGURE_DPI)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    extent = LAYOUT_RADIUS + NODE_RADIUS + 0.75
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent * (0.55 if len(names) == 2 else 1.0), extent * (0.65 if len(names) == 2 else 1.0))

    circles = {}
    for node in graph["nodes"]:
        x, y = pos[node["name"]]
        circle = Circle((x, y), NODE_RADIUS, facecolor=controller_colour(node["name"]), edgecolor=NODE_EDGE, zorder=3,
                        linewidth=INITIAL_EDGE_WIDTH if node["initial"] else NODE_EDGE_WIDTH)
        ax.add_patch(circle)
        circles[node["name"]] = circle
        size = 10 if len(node["name"]) <= 9 else max(6, int(90 / len(node["name"])))
        ax.text(x, y + 0.03, node["name"], ha="center", va="center", fontsize=size, zorder=4)
        ax.text(x, y - 0.11, f"{node['activations']} act.", ha="center", va="center", fontsize=7,
                color="#555555", zorder=4)

    per_pair: Counter = Counter()
    for edge in graph["edges"]:
        s, t = edge["source"], edge["target"]
        colour = CAUSE_COLOURS.get(edge["cause"], CAUSE_COLOURS[OTHER_CAUSE])
        width = min(EDGE_WIDTH_MAX, EDGE_WIDTH_MIN + EDGE_WIDTH_GAIN * (edge["count"] - 1))
        k = per_pair[(s, t)]
        per_pair[(s, t)] += 1
        if s == t:
            x, y = pos[s]
            theta = math.atan2(y, x) if (x, y) != (0.0, 0.0) else math.pi / 2
            a = (x + NODE_RADIUS * math.cos(theta - LOOP_HALF_ANGLE_RAD),
                 y + NODE_RADIUS * math.sin(theta - LOOP_HALF_ANGLE_RAD))
            b = (x + NODE_RADIUS * math.cos(theta + LOOP_HALF_ANGLE_RAD),
                 y + NODE_RADIUS * math.sin(theta + LOOP_HALF_ANGLE_RAD))
            rad = LOOP_RAD_FIRST + LOOP_RAD_STEP * k
            arrow = FancyArrowPatch(a, b, connectionstyle=f"arc3,rad={rad}", arrowstyle=ARROW_STYLE,
                                    mutation_scale=ARROW_MUTATION, color=colour, linewidth=width,
                                    shrinkA=0, shrinkB=0, zorder=2)
        else:
            a, b = pos[s], pos[t]
            rad = EDGE_RAD_FIRST + EDGE_RAD_STEP * k
            arrow = FancyArrowPatch(a, b, connectionstyle=f"arc3,rad={rad}", arrowstyle=ARROW_STYLE,
                                    mutation_scale=ARROW_MUTATION, color=colour, linewidth=width,
                                    patchA=circles[s], patchB=circles[t], shrinkA=2, shrinkB=2, zorder=2)
        ax.add_patch(arrow)
        # arc3's quadratic Bezier passes through mid + rad/2 * (dy, -dx) at its middle
        dx, dy = b[0] - a[0], b[1] - a[1]
        lx = 0.5 * (a[0] + b[0]) + 0.5 * rad * dy
        ly = 0.5 * (a[1] + b[1]) - 0.5 * rad * dx
        if s == t:  # beyond the loop's apex, away from the node
            ox, oy = lx - pos[s][0], ly - pos[s][1]
            norm = math.hypot(ox, oy) or 1.0
            lx, ly = lx + LOOP_LABEL_GAP * ox / norm, ly + LOOP_LABEL_GAP * oy / norm
        ax.text(lx, ly, _label(edge), ha="center", va="center", fontsize=9, color=colour, zorder=5,
                bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": colour, "linewidth": 0.6})

    used = [c for c in CAUSES + (OTHER_CAUSE,) if any(e["cause"] == c for e in graph["edges"])]
    handles = [Line2D([], [], color=CAUSE_COLOURS[c], linewidth=2, label=c) for c in used]
    handles.append(Line2D([], [], marker="o", linestyle="none", markerfacecolor=NODE_FACE,
                          markeredgecolor=NODE_EDGE, markeredgewidth=INITIAL_EDGE_WIDTH, markersize=10,
                          label="initial controller"))
    ax.legend(handles=handles, loc="lower right", fontsize=8, frameon=False)
    runs = len(graph.get("runs", []))
    ax.set_title(f"controller transitions: {graph.get('transitions', 0)} in {runs} run{'s' if runs != 1 else ''}",
                 fontsize=11)
    with rc_context({"svg.fonttype": "none"}):  # SVG text stays text (searchable, smaller)
        figure.savefig(svg, format="svg", bbox_inches="tight", metadata={"Date": None})
    figure.savefig(png, format="png", bbox_inches="tight")
    return svg, png
