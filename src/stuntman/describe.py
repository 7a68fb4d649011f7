"""What a scenario or a controller contains, as data (``stuntman describe``, ``stuntman list --json``).

``describe_scenario(name)``: its characters, the pool of each, the script, duration, props and parameters
(defaults and allowed values). ``describe_controller(name)``: one entry per implementation (character
kinds), each with its pre-conditions, post-conditions and expected performance as condition trees
(``Condition.tree``: the named checks with their AND/OR structure), its nominal start and its settings.
``summary(cls)`` and ``sentence(text)`` make the one clean sentence ``stuntman list`` shows.
Everything returned is JSON-serialisable.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import textwrap

SECTION_NAMES = ("Description", "Pre-conditions", "Post-conditions", "Expected performance", "Parameters",
                 "Source")
_SENTENCE_END = re.compile(r"(?<=[a-z0-9)\]'\"][.!?])\s+(?=[A-Z(])")
_ABBREVIATIONS = ("e.g.", "i.e.", "cf.", "vs.", "approx.", "Fig.", "Eq.", "Sec.", "No.")
LONG_SENTENCE_CHARS = 160  # a longer first sentence is cut at its first ";" or ":" ...
MIN_CLAUSE_CHARS = 20  # ... if the clause before it has at least this many characters


def _strip_rst(text: str) -> str:
    text = re.sub(r":[a-z]+:`([^`]*)`", r"\1", text)  # :ref:`x`, :class:`x`
    text = re.sub(r"``([^`]*)``", r"\1", text)
    text = re.sub(r"`([^`]*)`", r"\1", text)
    return " ".join(text.split())


def _first_sentence(text: str) -> str:
    pos = 0
    while True:
        m = _SENTENCE_END.search(text, pos)
        if m is None:
            return text
        head = text[:m.start()]
        if not head.endswith(_ABBREVIATIONS):
            return head
        pos = m.end()


def sentence(text: str) -> str:
    """One clean sentence: RST markup removed, whitespace collapsed, cut at the end of the first sentence
    (never inside one), capitalised, ending with a full stop."""
    s = _first_sentence(_strip_rst(text or "")).strip()
    if not s:
        return ""
    if len(s) > LONG_SENTENCE_CHARS:  # keep the main clause of a long sentence
        cut = min((i for i in (s.find("; "), s.find(": ")) if i >= MIN_CLAUSE_CHARS), default=-1)
        s = s[:cut] if cut > 0 else s
    first = s.split(" ", 1)[0].rstrip(",;:")
    if first.isalpha():  # not an identifier such as "skeleton3d" or "kneel-to-stand"
        s = s[0].upper() + s[1:]
    return s if s[-1] in ".!?" else s + "."


def _own_doc(cls) -> str:
    return cls.__dict__.get("__doc__") or ""


_HEADER = re.compile(r"^(?:``[\w-]+``\s*(?:/|,|and)?\s*)+(?:\[[^\]]*\])?[ \t]*\n((?:[ \t]+\S.*\n?)+)", re.M)


def _name_section(doc: str, name: str) -> str | None:
    """A shared (module) docstring's indented section whose header line names ``name`` and nothing else
    (``\`\`step-forward\`\` / \`\`step-back\`\```, ``\`\`policy-balance\`\` [terminator2d]``)."""
    for m in _HEADER.finditer(doc):
        header = m.group(0).split("\n", 1)[0]
        if f"``{name}``" in header:
            return textwrap.dedent(m.group(1))
    return None


def doc_section(cls, section: str) -> str:
    """The text of a docstring section (``Description``, ``Parameters``, ...) of ``cls`` (its own section
    in a shared family docstring first), RST removed; "" if absent."""
    doc = _own_doc(cls)
    part = _name_section(doc, cls.name) or doc
    names = "|".join(re.escape(s) for s in SECTION_NAMES)
    m = re.search(rf"^[ \t]*{re.escape(section)}\b[^\n:]*:?[ \t]*\n?(.*?)(?=^[ \t]*(?:{names})\b|\Z)", part,
                  re.M | re.S)
    return _strip_rst(m.group(1)) if m else ""


def summary(cls) -> str:
    """The one sentence ``stuntman list`` shows for a controller class: from its own section of a shared
    family docstring if there is one, else the first paragraph of its docstring, without the leading
    ``name [Tag] (kind):`` label."""
    doc = _own_doc(cls)
    section = _name_section(doc, cls.name)
    if section is not None:
        text = re.sub(r"^\s*Description\s*:?\s*", "", section)
    else:
        text = doc.strip().split("\n\n", 1)[0]
    text = _strip_rst(text)
    text = re.sub(rf"^{re.escape(cls.name)}\s*(?:\[[^\]]*\]\s*|\([^)]*\)\s*|on [\w-]+\s*)*:\s*", "", text)
    return sentence(text) or f"The {cls.name} controller."


def _plain(v):
    """JSON-safe: non-finite floats as strings, dataclasses and tuples as dicts and lists."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


# --- scenarios -------------------------------------------------------------------------------------------
def describe_scenario(name: str) -> dict:
    """A scenario's contents (with its parameters' defaults). KeyError for an unknown name."""
    from stuntman.controllers import registry as creg
    from stuntman.scenarios import registry as sreg

    sc = sreg.get(name)  # raises for an unknown name
    pkg = sreg.registry()[name][1]
    return {
        "name": name, "package": pkg, "description": sentence(sc.description),
        "duration_s": sc.duration_s,
        "characters": [{"name": c.name, "kind": c.kind, "pose": c.pose, "x": c.x, "y": c.y, "yaw_deg": c.yaw_deg,
                        "pool": list(sc.pools.get(c.name) or creg.pool_names(c.kind)),
                        "expected_sequence": list(sc.expected_sequence.get(c.name, []))}
                       for c in sc.characters],
        "fallback": sc.fallback,
        "script": list(sc.script),
        "props": [_plain(p) for p in sc.props],
        "parameters": [_plain(p.as_dict()) for p in sreg.parameter_specs(name)],
        "seed_effects": {"joint_noise_rad": sc.joint_noise_rad, "command_jitter_s": sc.command_jitter_s},
    }


# --- controllers -----------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def character_info(kind: str):
    """The CharacterInfo of a kind at the reference size (built once per process)."""
    from stuntman.characters import build_character

    return build_character(kind)[1]


def _implementation(cls, pkg: str) -> dict:
    from stuntman.controllers import registry as creg

    kind = cls.characters[0]
    try:
        c = cls(character_info(kind))  # conditions may be built per instance (in __init__)
    except Exception:  # noqa: BLE001 - a plugin whose constructor fails: its class-level conditions
        c = cls
    try:
        start = _plain(cls.nominal_start(kind))
    except Exception as e:  # a plugin's nominal_start must not break describe
        start = f"unavailable ({type(e).__name__}: {e})"
    return {
        "class": f"{cls.__module__}.{cls.__qualname__}", "file": creg.source_file(cls), "package": pkg,
        "characters": list(cls.characters),
        "summary": summary(cls),
        "preconditions": c.pre.tree(), "postconditions": c.post.tree(), "expected_performance": c.perf.tree(),
        "nominal_start": start,
        "settings": _plain({"weight": cls.weight, "sustaining": cls.sustaining, "time_budget_s": cls.time_budget_s,
                            "accepts": list(cls.accepts), "eval_horizon_s": cls.eval_horizon_s}),
        "parameters": doc_section(cls, "Parameters"),
    }


def describe_controller(name: str) -> dict:
    """Every implementation of a controller (one per character set). KeyError for an unknown name."""
    from stuntman.controllers import registry as creg

    reg = creg.registry()
    if name not in reg:
        creg.lookup(name)  # raises with the valid names
    return {"name": name, "implementations": [_implementation(cls, pkg) for cls, pkg in reg[name]]}


# --- text ------------------------------------------------------------------------------------------------
def tree_lines(tree: dict, indent: str = "  ", values: dict | None = None) -> list[str]:
    """A condition tree as indented lines: ``all of:`` / ``any of:`` groups and leaf labels. With
    ``values`` (leaf label -> bool, as logged), each line is marked ``[held]`` or ``[FAILED]``, groups
    evaluated by their AND/OR (``[?]`` where a value is missing)."""
    def mark(node) -> str:
        if values is None:
            return ""
        v = evaluate_tree(node, values)
        return "[?] " if v is None else ("[held] " if v else "[FAILED] ")

    def walk(node, depth: int) -> list[str]:
        pad = indent * depth
        op = node.get("op")
        if op in ("all", "any"):
            out = [f"{pad}{mark(node)}{'all of' if op == 'all' else 'any of'}:"]
            for p in node["parts"]:
                out += walk(p, depth + 1)
            return out
        return [f"{pad}{mark(node)}{node['label']}"]

    return walk(tree, 1)


def evaluate_tree(tree: dict, values: dict) -> bool | None:
    """The value of a condition tree from its leaves' logged values (None if one that matters is missing)."""
    op = tree.get("op")
    if op not in ("all", "any"):
        v = values.get(tree["label"])
        return None if v is None else bool(v)
    parts = [evaluate_tree(p, values) for p in tree["parts"]]
    if op == "all":
        return False if False in parts else (None if None in parts else True)
    return True if True in parts else (None if None in parts else False)


def scenario_text(d: dict) -> str:
    lines = [f"scenario {d['name']} [{d['package']}]: {d['description']}",
             f"duration: {d['duration_s']:g} s; fallback: {d['fallback']}",
             "characters:"]
    for c in d["characters"]:
        lines.append(f"  {c['name']}: {c['kind']} (pose {c['pose']}, at x={c['x']:g} y={c['y']:g}, "
                     f"heading {c['yaw_deg']:g} deg)")
        lines.append(f"    pool: {', '.join(c['pool'])}")
        if c["expected_sequence"]:
            lines.append(f"    expected sequence: {' -> '.join(c['expected_sequence'])}")
    lines.append("script:" + ("" if d["script"] else " none (no scripted commands)"))
    lines += [f"  {s}" for s in d["script"]]
    if d["props"]:
        lines.append("props: " + ", ".join(f"{p['kind']} at x={p['x']:g} y={p['y']:g}" for p in d["props"]))
    lines.append("parameters:" + ("" if d["parameters"] else " none"))
    for p in d["parameters"]:
        lines.append(f"  {p['name']} (default {p['default']!r}): {p['allowed']}  (--param {p['name']}=VALUE)")
    se = d["seed_effects"]
    lines.append(f"seed: initial joint angles +-{se['joint_noise_rad']:g} rad, scripted commands later by up to "
                 f"{se['command_jitter_s']:g} s")
    return "\n".join(lines)


def controller_text(d: dict) -> str:
    lines = []
    for impl in d["implementations"]:
        s = impl["settings"]
        lines.append(f"controller {d['name']} [{impl['package']}] ({', '.join(impl['characters'])}): {impl['summary']}")
        if impl.get("file"):
            lines.append(f"  file {impl['file']}")
        lines.append(f"  class {impl['class']}; weight {s['weight']}; "
                     f"{'sustaining (keeps control on success)' if s['sustaining'] else 'transition (hands over on success)'}"
                     + (f"; time budget {s['time_budget_s']} s" if s["time_budget_s"] != "inf" else "")
                     + (f"; accepts while active: {', '.join(s['accepts'])}" if s["accepts"] else ""))
        for key, title in (("preconditions", "pre-conditions"), ("postconditions", "post-conditions"),
                           ("expected_performance", "expected performance (fails as soon as this is false)")):
            lines.append(f"  {title}:")
            lines += ["  " + ln for ln in tree_lines(impl[key])]
        start = impl["nominal_start"]
        if isinstance(start, dict):
            ch = start.get("character") or {}
            goal = start.get("goal") or {}
            extra = []
            if start.get("props"):
                extra.append("props: " + ", ".join(p["kind"] for p in start["props"]))
            if goal.get("command"):
                extra.append(f"goal: {' '.join([goal['command'], *goal.get('args', [])])}")
            if start.get("others"):
                extra.append(f"{len(start['others'])} other character(s) run by {start['others_controller']}")
            lines.append(f"  nominal start: {ch.get('kind')} in pose {ch.get('pose')!r} ({ch.get('placement')})"
                         + ("; " + "; ".join(extra) if extra else ""))
        else:
            lines.append(f"  nominal start: {start}")
        if impl["parameters"]:
            lines.append("  parameters: " + impl["parameters"])
    return "\n".join(lines)
