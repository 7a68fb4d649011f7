"""Named, composable conditions (paper section 3.2-3.4).

A condition is a predicate over the shared sensors (and the supervisor's goal) with a name and a kind:

    ``C_b``      balance: COM and its velocity relative to the support polygon
    ``C_e``      environment: contacts, ground, props
    ``R(q)``     a region of the character's state space (posture, speeds)
    ``R(q_t)``   a target region given by the user (a command)

Conditions combine with ``&``, ``|`` and ``~``. ``holds`` is the fast path used every tick;
``report`` evaluates every leaf and returns ``{"kind:name": bool}``, so a log line can say exactly which
condition held or failed.

Example::

    slow = Condition("com_speed<0.3", "C_b", lambda s, g: s.com_speed < 0.3)
    pre = slow & Condition("feet_on_ground", "C_e", lambda s, g: s.feet_on_ground)
"""

from __future__ import annotations

from typing import Any, Callable

KINDS = ("C_b", "C_e", "R(q)", "R(q_t)")

Predicate = Callable[[Any, Any], bool]


class Condition:
    """A named leaf predicate ``fn(sensors, goal) -> bool``."""

    def __init__(self, name: str, kind: str, fn: Predicate):
        if kind not in KINDS:
            raise ValueError(f"unknown condition kind {kind!r}; valid: {', '.join(KINDS)}")
        self.name, self.kind, self.fn = name, kind, fn

    @property
    def label(self) -> str:
        return f"{self.kind}:{self.name}"

    def holds(self, s, goal=None) -> bool:
        return bool(self.fn(s, goal))

    def report(self, s, goal=None) -> dict[str, bool]:
        return {self.label: self.holds(s, goal)}

    def failed(self, s, goal=None) -> list[str]:
        """Labels of the leaves that are false."""
        return [k for k, v in self.report(s, goal).items() if not v]

    def tree(self) -> dict:
        """The structure, for ``describe`` and ``explain``: a leaf is ``{"label", "kind"}``; a combination
        is ``{"op": "all" | "any", "parts": [...]}``; a negation ``{"op": "not", "label", "parts": [part]}``
        keeps its label because ``report`` reports it as one check. ``report`` gives every leaf's value by
        the same labels."""
        return {"label": self.label, "kind": self.kind}

    def __and__(self, other: "Condition") -> "Condition":
        return All(self, other)

    def __or__(self, other: "Condition") -> "Condition":
        return Any_(self, other)

    def __invert__(self) -> "Condition":
        return Not(self)

    def __repr__(self) -> str:
        return self.label


class _Compound(Condition):
    """A combination of conditions (flattened); ``report`` lists every leaf without short-circuiting."""

    symbol = ""
    kind_name = ""

    def __init__(self, *parts: Condition):
        flat: list[Condition] = []
        for p in parts:
            flat.extend(p.parts if isinstance(p, type(self)) else [p])
        self.parts = tuple(flat)
        self.kind, self.name = self.kind_name, f" {self.symbol} ".join(p.label for p in self.parts)
        # what ``holds`` calls for each part: a leaf's predicate itself where its class keeps
        # Condition.holds (``bool(fn(s, goal))``: the same truth value, one Python call less per leaf)
        self._tests = tuple(p.fn if type(p).holds is Condition.holds else p.holds for p in self.parts)

    @property
    def label(self) -> str:
        return "(" + self.name + ")"

    def report(self, s, goal=None) -> dict[str, bool]:
        out: dict[str, bool] = {}
        for p in self.parts:
            out.update(p.report(s, goal))
        return out

    def tree(self) -> dict:
        return {"op": self.kind_name, "parts": [p.tree() for p in self.parts]}


class All(_Compound):
    """Conjunction; ``holds`` short-circuits."""

    symbol, kind_name = "&", "all"

    def holds(self, s, goal=None) -> bool:
        for test in self._tests:  # a plain loop: about half the cost of all(<generator>) at this size
            if not test(s, goal):
                return False
        return True

    def failed(self, s, goal=None) -> list[str]:
        return [k for p in self.parts if not p.holds(s, goal) for k in p.failed(s, goal)]


class Any_(_Compound):
    """Disjunction (a union of condition instances, paper eq. 1)."""

    symbol, kind_name = "|", "any"

    def holds(self, s, goal=None) -> bool:
        for test in self._tests:
            if test(s, goal):
                return True
        return False

    def failed(self, s, goal=None) -> list[str]:
        return [] if self.holds(s, goal) else [k for p in self.parts for k in p.failed(s, goal)]


class Not(Condition):
    def __init__(self, part: Condition):
        self.part = part
        self.kind, self.name = part.kind, "not " + part.label

    @property
    def label(self) -> str:
        return self.name

    def holds(self, s, goal=None) -> bool:
        return not self.part.holds(s, goal)

    def report(self, s, goal=None) -> dict[str, bool]:
        return {self.label: self.holds(s, goal)}

    def failed(self, s, goal=None) -> list[str]:
        return [] if self.holds(s, goal) else [self.label]

    def tree(self) -> dict:
        return {"op": "not", "label": self.label, "kind": self.kind, "parts": [self.part.tree()]}


class Always(Condition):
    """A condition that always holds (e.g. the fallback's pre-condition)."""

    def __init__(self, name: str = "always", kind: str = "R(q)"):
        super().__init__(name, kind, lambda s, g: True)


class Never(Condition):
    """A condition that never holds (e.g. the post-condition of a controller that only sustains)."""

    def __init__(self, name: str = "never", kind: str = "R(q)"):
        super().__init__(name, kind, lambda s, g: False)


# --- a small library of standard conditions --------------------------------------------------------------
def com_in_support(margin_m: float = 0.0) -> Condition:
    return Condition(f"com_in_support(margin>{margin_m:g}m)", "C_b", lambda s, g: s.support_margin > margin_m)


def com_speed_below(v: float) -> Condition:
    return Condition(f"|com_vel|<{v:g}m/s", "C_b", lambda s, g: s.com_speed < v)


def com_acc_below(a: float) -> Condition:
    return Condition(f"|com_acc|<{a:g}m/s2", "C_b", lambda s, g: s.com_acc_norm < a)


def capture_point_in_support(margin_m: float = 0.0) -> Condition:
    return Condition(f"capture_point_in_support(margin>{margin_m:g}m)", "C_b",
                     lambda s, g: s.capture_margin > margin_m)


def feet_on_ground() -> Condition:
    return Condition("both_feet_on_ground", "C_e", lambda s, g: s.feet_on_ground)


def only_feet_touch() -> Condition:
    return Condition("only_feet_touch_ground", "C_e", lambda s, g: not s.non_foot_contact)


def posture_near(pose: str, joints: tuple[str, ...], tol_rad: float) -> Condition:
    return Condition(f"posture({pose};{','.join(joints)})<{tol_rad:g}rad", "R(q)",
                     lambda s, g: s.posture_deviation(pose, joints) < tol_rad)


def trunk_tilt_below(deg: float) -> Condition:
    import math
    rad = math.radians(deg)
    return Condition(f"trunk_tilt<{deg:g}deg", "R(q)", lambda s, g: s.trunk_tilt < rad)


def at_rest() -> Condition:
    return Condition("at_rest", "R(q)", lambda s, g: s.at_rest)


def standing() -> Condition:
    """``Sensors.standing``: both feet down, COM over the support, trunk upright, pelvis near its standing
    height, COM slow, nothing but the feet touching."""
    return Condition("standing", "C_b", lambda s, g: s.standing)


LYING_ORIENTATIONS = ("supine", "prone", "side")


def lying(orientation: str) -> Condition:
    """``Sensors.lying`` with the trunk ``orientation`` ("supine", "prone" or "side"; label
    ``<orientation>_lying``)."""
    if orientation not in LYING_ORIENTATIONS:
        raise ValueError(f"unknown lying orientation {orientation!r}; valid: {', '.join(LYING_ORIENTATIONS)}")
    return Condition(f"{orientation}_lying", "C_e", lambda s, g: s.orientation == orientation and s.lying)


def commanded(name: str) -> Condition:
    return Condition(f"command=={name}", "R(q_t)", lambda s, g: g is not None and g.command == name)


def space_clear(clearance_m: float) -> Condition:
    """No other character in the way (``Sensors.others_in_the_way``): none touches this one and no body
    of another comes within ``clearance_m`` of one of its bodies (centres of mass). A get-up route's
    space to rise; the supervisor checks it for every controller with ``space_clearance_m`` (see
    ``control.supervisor``), and any controller may also put it in its own pre-conditions."""
    return Condition(f"space_clear(no other character within {clearance_m:g}m)", "C_e",
                     lambda s, g: not s.others_in_the_way(clearance_m))
