"""Controller timelines from run events: segment extraction and a PNG plot.

This module only reads run records (lists of event dicts); it never drives the
simulation and imports no other stuntman subpackage.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .colors import controller_colours

Segment = tuple[float, float, str]  # (t_start_s, t_end_s, controller_name)

ACTIVATE_EVENT = "activate"

# Marker style per event kind: (matplotlib marker, colour, label).
EVENT_MARKERS: dict[str, tuple[str, str, str]] = {
    "push": ("^", "red", "push"),
    "command": ("o", "blue", "command"),
    "failure": ("x", "black", "failure"),
    "success": ("*", "green", "success"),
}

FIGURE_WIDTH_IN = 10.0
FIGURE_ROW_HEIGHT_IN = 0.8
FIGURE_EXTRA_HEIGHT_IN = 1.6
FIGURE_DPI = 100
BAR_HEIGHT_ROWS = 0.6
MARKER_SIZE_PT = 7.0
MARKER_OFFSET_ROWS = -0.5 * BAR_HEIGHT_ROWS  # markers sit on the top edge of their row's bar
BAR_LABEL_MIN_FRACTION = 0.06  # label a bar in place if it spans >= this share of the axis
BAR_LABEL_FONT_PT = 7
UNKNOWN_CHARACTER = "?"
LEGEND_ANCHOR_AXES = (1.01, 1.0)  # legend just right of the axes, top-aligned


def _event_character(event: dict) -> str:
    """Character name of an event, as a string ('?' when missing)."""
    name = event.get("character")
    return UNKNOWN_CHARACTER if name is None else str(name)


def controller_segments(events: list[dict], sim_time: float) -> dict[str, list[Segment]]:
    """Per character, the time intervals during which each controller was active.

    A segment starts at an event whose ``'event'`` is ``'activate'`` (its
    ``'controller'`` names the controller) and ends at the next ``'activate'``
    of the same character, or at ``sim_time``. Other event kinds ('success',
    'failure', 'command', 'push', 'preempt', ...) do not start segments.

    Events of one character are taken in time order (stable sort on ``'t'``).
    Characters appear in the returned dict in order of first appearance in
    ``events``; a character that has events but never activates a controller
    maps to an empty list. Segment ends are never before their starts (an
    activation after ``sim_time`` gives a zero-length segment).
    """
    activations: dict[str, list[tuple[float, str]]] = {}
    for event in events:
        character = _event_character(event)
        per_character = activations.setdefault(character, [])
        if event.get("event") == ACTIVATE_EVENT:
            per_character.append((float(event["t"]), str(event.get("controller"))))

    segments: dict[str, list[Segment]] = {}
    for character, starts in activations.items():
        ordered = sorted(starts, key=lambda item: item[0])
        ends = [t for t, _ in ordered[1:]] + [float(sim_time)]
        segments[character] = [
            (t_start, max(t_start, t_end), name)
            for (t_start, name), t_end in zip(ordered, ends)
        ]
    return segments


def _controller_colours(segments: dict[str, list[Segment]]) -> dict[str, str]:
    """``{controller: '#rrggbb'}`` for every controller in ``segments`` (in order of first appearance);
    each colour depends on the name alone (:func:`stuntman.render.colors.controller_colour`)."""
    return controller_colours(name for rows in segments.values() for _, _, name in rows)


def _row_characters(segments: dict[str, list[Segment]], events: Iterable[dict]) -> list[str]:
    """Characters to plot: those with segments first, then any only seen in events."""
    rows = list(segments)
    for event in events:
        character = _event_character(event)
        if character not in rows:
            rows.append(character)
    return rows


def plot_timeline(
    segments: dict[str, list[Segment]],
    events: list[dict],
    sim_time: float,
    out_path: str | os.PathLike,
) -> None:
    """Write a PNG timeline: one row per character, one coloured bar per controller segment.

    A controller has the same colour on every row and in every run, plot, video
    and replay page (:mod:`stuntman.render.colors`; a legend lists them, and bars
    wide enough carry the name). Events of kind 'push' (red triangle),
    'command' (blue dot), 'failure' (black x) and 'success' (green star) are
    marked at their time on their character's row. Uses a standalone
    :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state), so no
    figure is left open.
    """
    rows = _row_characters(segments, events)
    row_index = {character: index for index, character in enumerate(rows)}
    colours = _controller_colours(segments)
    x_max = max(float(sim_time), 0.0)
    label_min_width_s = BAR_LABEL_MIN_FRACTION * x_max

    height_in = FIGURE_EXTRA_HEIGHT_IN + FIGURE_ROW_HEIGHT_IN * max(len(rows), 1)
    figure = Figure(figsize=(FIGURE_WIDTH_IN, height_in), dpi=FIGURE_DPI)
    FigureCanvasAgg(figure)  # explicit Agg canvas; never touches pyplot or a display
    axes = figure.add_subplot()

    # one collection per (row, controller) and one line per event kind: a figure's size does not grow with
    # the number of segments and events of a long run
    for character, character_segments in segments.items():
        y = row_index[character]
        spans: dict[str, list[tuple[float, float]]] = {}
        for t_start, t_end, name in character_segments:
            spans.setdefault(name, []).append((t_start, t_end - t_start))
            if x_max > 0 and t_end - t_start >= label_min_width_s:
                axes.text(0.5 * (t_start + t_end), y, name, ha="center", va="center",
                          fontsize=BAR_LABEL_FONT_PT, clip_on=True)
        for name, xranges in spans.items():
            axes.broken_barh(xranges, (y - 0.5 * BAR_HEIGHT_ROWS, BAR_HEIGHT_ROWS), facecolors=colours[name],
                             edgecolor="white", linewidth=0.5)

    used_kinds: list[str] = []
    marks: dict[str, tuple[list[float], list[float]]] = {}
    for event in events:
        kind = event.get("event")
        if kind not in EVENT_MARKERS or "t" not in event:
            continue
        xs, ys = marks.setdefault(kind, ([], []))
        xs.append(float(event["t"]))
        ys.append(row_index[_event_character(event)] + MARKER_OFFSET_ROWS)
        if kind not in used_kinds:
            used_kinds.append(kind)
    for kind, (xs, ys) in marks.items():
        marker, colour, _ = EVENT_MARKERS[kind]
        axes.plot(xs, ys, linestyle="none", marker=marker, color=colour, markersize=MARKER_SIZE_PT, zorder=3)

    handles = [Patch(facecolor=colour, label=name) for name, colour in colours.items()]
    for kind in used_kinds:
        marker, colour, label = EVENT_MARKERS[kind]
        handles.append(axes.plot([], [], linestyle="none", marker=marker, color=colour,
                                 label=label)[0])
    if handles:
        axes.legend(handles=handles, loc="upper left", bbox_to_anchor=LEGEND_ANCHOR_AXES,
                    fontsize="small", frameon=False)

    axes.set_yticks(range(len(rows)), rows)
    axes.set_ylim(max(len(rows), 1) - 0.5, -0.5)  # first character on top
    axes.set_xlim(0.0, x_max if x_max > 0 else 1.0)
    axes.set_xlabel("time [s]")
    axes.set_title("controller timeline")
    axes.grid(axis="x", alpha=0.3)
    figure.savefig(Path(out_path), format="png", bbox_inches="tight")
