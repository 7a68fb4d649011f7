"""Tests for the control framework: conditions, the supervisor's arbitration rules and composites.

The sensors are real (a planar terminator standing in a World, read by its SensorSuite); the controllers
are small toys defined here whose conditions read either a real sensor value or a switch the test flips.
The test drives time by writing ``data.time`` before each ``SensorSuite.update``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from stuntman.control.composite import CompositeController
from stuntman.control.conditions import Always, Condition
from stuntman.control.controller import Command, Controller
from stuntman.control.supervisor import COMMAND_BOOST, POLL_INTERVAL_S, Supervisor
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World

EVENT_KEYS = {"t", "character", "event", "controller", "scores", "reason"}
DT = 0.01  # control tick

# conditions on the real sensors of a standing character
STANDING = Condition("standing", "C_b", lambda s, g: s.standing)
FEET_DOWN = Condition("feet_on_ground", "C_e", lambda s, g: s.feet_on_ground)
LYING = Condition("lying", "C_e", lambda s, g: s.lying)
NEVER = Condition("never", "R(q)", lambda s, g: False)


class Rig:
    """A standing terminator2d, its sensors, a switchboard for toy conditions and an event recorder."""

    def __init__(self):
        self.world = World([CharacterConfig("terminator2d")])
        self.world.reset()
        self.suite = SensorSuite(self.world)
        self.info = self.world.characters[0].info
        self.flags: dict[str, bool] = {}
        self.events: list[dict] = []

    def switch(self, name: str, value: bool = True, kind: str = "R(q)") -> Condition:
        self.flags[name] = value
        return Condition(name, kind, lambda s, g: self.flags[name])

    def sense(self, t: float):
        self.world.data.time = t
        mujoco.mj_forward(self.world.model, self.world.data)
        return self.suite.update()[0]

    def sink(self, e: dict) -> None:
        assert set(e) >= EVENT_KEYS, e
        self.events.append(e)

    def kinds(self, start: int = 0) -> list[tuple[str, str]]:
        return [(e["event"], e["controller"]) for e in self.events[start:]]

    def toy(self, name: str, weight: int, pre: Condition | None = None, post: Condition | None = None,
            perf: Condition | None = None) -> "Toy":
        attrs = {"name": name, "weight": weight, "pre": pre or FEET_DOWN, "post": post or NEVER,
                 "perf": perf or Always()}
        cls = type(f"Toy_{name}", (Toy,), attrs)
        return cls(self.info)


class Toy(Controller):
    """A controller that holds a constant pose and counts its activations."""

    def __init__(self, info):
        super().__init__(info)
        n = info.nu
        self.cmd = Command("pd", np.full(n, 0.01 * self.weight), np.full(n, 100.0), np.full(n, 5.0))
        self.activations = 0
        self.deactivations = 0

    def on_activate(self, s):
        self.activations += 1

    def on_deactivate(self, s):
        self.deactivations += 1

    def step(self, s):
        return self.cmd


@pytest.fixture
def rig():
    return Rig()


def _sup(rig, pool, fallback):
    return Supervisor("c0", pool, fallback=fallback, sink=rig.sink)


# --- conditions -----------------------------------------------------------------------------------
def test_condition_composition_report_and_failed(rig):
    s = rig.sense(0.0)
    a, b = STANDING, LYING
    c = Condition("slow", "R(q)", lambda s, g: s.com_speed < 0.1)
    assert a.label == "C_b:standing" and b.label == "C_e:lying"
    assert a.holds(s) and not b.holds(s) and c.holds(s)

    both = a & b & c
    assert not both.holds(s)
    assert both.report(s) == {"C_b:standing": True, "C_e:lying": False, "R(q):slow": True}
    assert both.failed(s) == ["C_e:lying"]
    assert len(both.parts) == 3  # nested conjunctions are flattened

    either = b | a
    assert either.holds(s) and either.failed(s) == []
    assert set(either.report(s)) == {"C_e:lying", "C_b:standing"}
    neither = b | ~a
    assert not neither.holds(s)
    assert neither.failed(s) == ["C_e:lying", "not C_b:standing"]

    notb = ~b
    assert notb.holds(s) and notb.failed(s) == [] and notb.report(s) == {"not C_e:lying": True}
    assert (~a).failed(s) == ["not C_b:standing"]
    assert (~~b).holds(s) is False

    mixed = a & (b | ~c)
    assert mixed.report(s) == {"C_b:standing": True, "C_e:lying": False, "not R(q):slow": False}
    assert mixed.failed(s) == ["C_e:lying", "not R(q):slow"]
    # goal-dependent (command) conditions see the goal
    cmd = Condition("command==sit", "R(q_t)", lambda s, g: g == "sit")
    assert cmd.holds(s, "sit") and not cmd.holds(s, None)


def test_condition_holds_short_circuits_but_report_evaluates_every_leaf(rig):
    s = rig.sense(0.0)
    calls = []
    first = Condition("first", "C_b", lambda s, g: calls.append("first") or False)
    second = Condition("second", "C_b", lambda s, g: calls.append("second") or True)
    assert not (first & second).holds(s)
    assert calls == ["first"]
    calls.clear()
    assert (first & second).report(s) == {"C_b:first": False, "C_b:second": True}
    assert calls == ["first", "second"]


def test_condition_unknown_kind_raises():
    with pytest.raises(ValueError, match=r"C_b.*C_e.*R\(q\).*R\(q_t\)"):
        Condition("x", "C_x", lambda s, g: True)


# --- arbitration ------------------------------------------------------------------------------------
def test_highest_score_wins_and_pre_false_scores_zero(rig):
    low, high, lying, fb = rig.toy("low", 5), rig.toy("high", 12), rig.toy("lying", 19, pre=LYING), rig.toy("fb", 1)
    sup = _sup(rig, [low, lying, high, fb], "fb")
    s = rig.sense(0.0)
    cmd = sup.tick(s)
    assert sup.active is high and cmd is high.cmd
    assert high.activations == 1
    (e,) = rig.events
    assert e["event"] == "activate" and e["controller"] == "high" and e["character"] == "c0"
    assert e["scores"] == {"low": 5, "lying": 0, "high": 12, "fb": 1}
    assert e["reason"] == "no active controller"
    assert e["t"] == 0.0
    assert lying.preconditions(s) == 0 and high.preconditions(s) == 12
    assert lying.explain_pre(s) == {"C_e:lying": False}


@pytest.mark.parametrize("order, winner", [(("a", "b"), "a"), (("b", "a"), "b")])
def test_ties_go_to_the_earlier_controller(rig, order, winner):
    toys = {n: rig.toy(n, 10) for n in order}
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [toys[n] for n in order] + [fb], "fb")
    sup.tick(rig.sense(0.0))
    assert sup.active.name == winner
    assert rig.events[0]["scores"][order[0]] == rig.events[0]["scores"][order[1]] == 10


def test_fallback_when_nothing_scores(rig):
    a = rig.toy("a", 10, pre=LYING)
    fb = rig.toy("fb", 1, pre=NEVER)  # even the fallback's own pre-condition fails
    sup = _sup(rig, [a, fb], "fb")
    cmd = sup.tick(rig.sense(0.0))
    assert sup.active is fb and cmd is fb.cmd
    (e,) = rig.events
    assert e["event"] == "activate" and e["controller"] == "fb"
    assert e["scores"] == {"a": 0, "fb": 0}
    assert "fallback" in e["reason"]


def test_supervisor_rejects_bad_pools(rig):
    a, b = rig.toy("a", 5), rig.toy("a", 6)
    with pytest.raises(ValueError, match="unique"):
        Supervisor("c0", [a, b], fallback="a")
    with pytest.raises(ValueError, match="fallback"):
        Supervisor("c0", [a], fallback="default")


# --- commands ---------------------------------------------------------------------------------------
def test_command_boosts_lower_weight_controller_and_preempts(rig):
    big, small, fb = rig.toy("big", 15), rig.toy("small", 5), rig.toy("fb", 1)
    sup = _sup(rig, [big, small, fb], "fb")
    sup.tick(rig.sense(0.0))
    assert sup.active is big
    n = len(rig.events)
    sup.command("small", ("fast",))
    assert sup.active is big  # takes effect on the next tick only
    cmd = sup.tick(rig.sense(DT))
    assert sup.active is small and cmd is small.cmd
    assert rig.kinds(n) == [("command", "small"), ("preempt", "big"), ("activate", "small")]
    command, preempt, activate = rig.events[n:]
    assert command["reason"] == "accepted"
    assert command["scores"] == {"big": 15, "small": 5 + COMMAND_BOOST, "fb": 1}
    assert preempt["reason"] == "command small"
    assert activate["reason"] == "command small" and activate["t"] == DT
    assert big.deactivations == 1 and small.activations == 1
    assert sup.goal.command == "small" and sup.goal.args == ("fast",)
    assert sup.sequence == ["big", "small"]
    # commanding the active controller again changes nothing
    n = len(rig.events)
    sup.command("small")
    sup.tick(rig.sense(2 * DT))
    assert rig.kinds(n) == [("command", "small")] and rig.events[n]["reason"] == "already active"
    assert small.activations == 1


def test_command_refused_when_preconditions_fail(rig):
    big = rig.toy("big", 15)
    sitter = rig.toy("sitter", 5, pre=FEET_DOWN & LYING)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [big, sitter, fb], "fb")
    sup.tick(rig.sense(0.0))
    n = len(rig.events)
    sup.command("sitter")
    cmd = sup.tick(rig.sense(DT))
    assert sup.active is big and cmd is big.cmd
    assert rig.kinds(n) == [("command", "sitter")]
    e = rig.events[n]
    assert e["reason"].startswith("refused")
    assert "C_e:lying" in e["reason"]
    assert "C_e:feet_on_ground" not in e["reason"]  # only the failed leaves are named
    assert e["scores"]["sitter"] == 0
    assert big.deactivations == 0 and sitter.activations == 0
    assert sup.goal.command is None


def test_unknown_command_raises_with_valid_names(rig):
    sup = _sup(rig, [rig.toy("walk", 5), rig.toy("sit", 6), rig.toy("fb", 1)], "fb")
    with pytest.raises(ValueError) as exc:
        sup.command("dance")
    msg = str(exc.value)
    assert "dance" in msg and "walk" in msg and "sit" in msg and "fb" in msg
    assert "\n" not in msg


# --- failure and success ------------------------------------------------------------------------------
def test_failure_is_logged_and_failed_controller_excluded(rig):
    ok = rig.switch("a_ok")
    a = rig.toy("a", 15, perf=ok)
    b = rig.toy("b", 10)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [a, b, fb], "fb")
    sup.tick(rig.sense(0.0))
    sup.tick(rig.sense(DT))
    assert sup.active is a and rig.kinds() == [("activate", "a")]
    rig.flags["a_ok"] = False
    s = rig.sense(2 * DT)
    cmd = sup.tick(s)
    assert rig.kinds(1) == [("failure", "a"), ("activate", "b")]
    failure, activate = rig.events[1:]
    assert "R(q):a_ok" in failure["reason"]
    assert activate["scores"]["a"] == 0 and a.preconditions(s) == 15  # excluded although it applies
    assert activate["reason"] == "after failure of a"
    assert sup.active is b and cmd is b.cmd
    assert a.deactivations == 1


def test_time_budget_failure(rig):
    a = rig.toy("a", 15)
    type(a).time_budget_s = 0.05
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [a, fb], "fb")
    sup.tick(rig.sense(1.0))
    sup.tick(rig.sense(1.04))
    assert sup.active is a
    sup.tick(rig.sense(1.06))
    assert rig.kinds() == [("activate", "a"), ("failure", "a"), ("activate", "fb")]
    assert "time budget" in rig.events[1]["reason"]


def test_success_logged_once_and_winner_holds(rig):
    done = rig.switch("a_done", False)
    a = rig.toy("a", 15, post=done)
    b = rig.toy("b", 10)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [a, b, fb], "fb")
    sup.tick(rig.sense(0.0))
    rig.flags["a_done"] = True
    t = DT
    for _ in range(30):  # 0.3 s: several poll intervals
        assert sup.tick(rig.sense(t)) is a.cmd
        t += DT
    assert rig.kinds() == [("activate", "a"), ("success", "a")]
    assert "R(q):a_done" in rig.events[1]["reason"]
    assert rig.events[1]["t"] == DT
    assert sup.active is a and sup.succeeded and a.activations == 1
    assert sup.sequence == ["a"]


def test_holder_yields_only_to_a_strictly_better_controller_at_the_next_poll(rig):
    done = rig.switch("a_done", False)
    a = rig.toy("a", 10, post=done)
    equal = rig.toy("equal", 10, pre=rig.switch("equal_ok", False))  # ahead of a in pool order
    better = rig.toy("better", 12, pre=rig.switch("better_ok", False))
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [equal, a, better, fb], "fb")
    sup.tick(rig.sense(0.0))
    assert sup.active is a
    rig.flags["a_done"] = True
    t_success = 1.0
    sup.tick(rig.sense(t_success))
    assert rig.kinds() == [("activate", "a"), ("success", "a")]
    # a controller that only ties the holder (and wins the tie by pool order) does not take over
    rig.flags["equal_ok"] = True
    t_poll = t_success + POLL_INTERVAL_S
    sup.tick(rig.sense(t_poll))
    assert sup.active is a and len(rig.events) == 2
    # a strictly better one appears between polls: it waits for the next poll
    t_poll = t_poll + POLL_INTERVAL_S
    rig.flags["better_ok"] = True
    sup.tick(rig.sense(t_poll - 0.5 * POLL_INTERVAL_S))
    assert sup.active is a and len(rig.events) == 2
    cmd = sup.tick(rig.sense(t_poll))
    assert sup.active is better and cmd is better.cmd
    assert rig.kinds(2) == [("activate", "better")]
    e = rig.events[2]
    assert e["reason"] == "poll while a holds its post-condition"
    assert e["scores"] == {"equal": 10, "a": 10, "better": 12, "fb": 1}
    assert a.deactivations == 1 and not sup.succeeded


def test_holder_counts_with_its_weight_when_its_precondition_dips(rig):
    pre = rig.switch("a_pre")
    done = rig.switch("a_done")
    a = rig.toy("a", 10, pre=pre, post=done)
    b = rig.toy("b", 8)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [a, b, fb], "fb")
    sup.tick(rig.sense(0.0))  # activates a; its post already holds -> success
    assert rig.kinds() == [("activate", "a"), ("success", "a")]
    rig.flags["a_pre"] = False  # e.g. while absorbing a push
    for k in range(1, 40):
        sup.tick(rig.sense(k * DT))
    assert sup.active is a and len(rig.events) == 2


# --- the default post-condition ---------------------------------------------------------------------
def test_controller_without_postcondition_never_succeeds(rig):
    class Plain(Controller):
        name = "plain"

        def step(self, s):
            return Command("pd", np.zeros(self.info.nu), np.zeros(self.info.nu), np.zeros(self.info.nu))

    p = Plain(rig.info)
    s = rig.sense(0.0)
    assert p.postconditions(s) is False
    sup = _sup(rig, [p], "plain")
    sup.tick(s)
    assert [e["event"] for e in rig.events] == ["activate"]


# --- composites ---------------------------------------------------------------------------------------
def _composite(rig, x_perf=None, y_pre=None, y_perf=None):
    x = rig.toy("x", 8, perf=x_perf)
    y = rig.toy("y", 6, pre=y_pre, perf=y_perf)
    return CompositeController(rig.info, "combo", [x, y]), x, y


def test_composite_scores_as_best_child(rig):
    x_pre = rig.switch("x_pre")
    x = rig.toy("x", 8, pre=x_pre)
    y = rig.toy("y", 6)
    combo = CompositeController(rig.info, "combo", [x, y])
    s = rig.sense(0.0)
    assert combo.weight == 8
    assert combo.preconditions(s) == 8
    rig.flags["x_pre"] = False
    s = rig.sense(DT)
    assert combo.preconditions(s) == 6
    capped = CompositeController(rig.info, "capped", [rig.toy("x2", 8), rig.toy("y2", 6)], weight=7)
    assert capped.preconditions(s) == 7
    with pytest.raises(ValueError):
        CompositeController(rig.info, "empty", [])


def test_composite_child_failure_switches_child_then_composite_fails(rig):
    x_ok, y_ok = rig.switch("x_ok"), rig.switch("y_ok")
    combo, x, y = _composite(rig, x_perf=x_ok, y_perf=y_ok)
    other, fb = rig.toy("other", 3), rig.toy("fb", 1)
    sup = _sup(rig, [combo, other, fb], "fb")
    cmd = sup.tick(rig.sense(0.0))
    assert sup.active is combo and cmd is x.cmd and combo.active is x
    assert sorted(rig.kinds()) == [("activate", "combo"), ("activate", "combo/x")]
    by_name = {e["controller"]: e for e in rig.events}
    assert by_name["combo"]["scores"]["combo"] == 8
    assert by_name["combo/x"]["reason"] == "composite activated"
    assert by_name["combo/x"]["scores"] == {"x": 8, "y": 6}

    rig.flags["x_ok"] = False  # child x fails: the composite hands over to y and carries on
    cmd = sup.tick(rig.sense(DT))
    assert sup.active is combo and combo.active is y and cmd is y.cmd
    assert rig.kinds(2) == [("failure", "combo/x"), ("activate", "combo/y")]
    assert rig.events[3]["reason"] == "after failure of x"
    assert rig.events[3]["scores"] == {"x": 0, "y": 6}
    assert x.deactivations == 1 and y.activations == 1

    rig.flags["y_ok"] = False  # y fails too; x (just failed earlier) takes over again inside the composite
    rig.flags["x_ok"] = True
    sup.tick(rig.sense(2 * DT))
    assert combo.active is x and sup.active is combo
    assert rig.kinds(4) == [("failure", "combo/y"), ("activate", "combo/x")]


def test_composite_activation_is_logged_before_its_first_child(rig):
    combo, x, y = _composite(rig)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [combo, fb], "fb")
    sup.tick(rig.sense(0.0))
    assert rig.kinds() == [("activate", "combo"), ("activate", "combo/x")]


def test_composite_fails_when_no_child_can_continue(rig):
    x_ok = rig.switch("x_ok")
    y_pre = rig.switch("y_pre")
    combo, x, y = _composite(rig, x_perf=x_ok, y_pre=y_pre)
    other, fb = rig.toy("other", 3), rig.toy("fb", 1)
    sup = _sup(rig, [combo, other, fb], "fb")
    sup.tick(rig.sense(0.0))
    rig.flags["x_ok"] = False
    rig.flags["y_pre"] = False
    cmd = sup.tick(rig.sense(DT))
    assert rig.kinds(2) == [("failure", "combo/x"), ("failure", "combo"), ("activate", "other")]
    assert rig.events[3]["reason"].startswith("no child of combo can continue after x: ")
    assert rig.events[4]["scores"]["combo"] == 0
    assert sup.active is other and cmd is other.cmd
    assert x.deactivations == 1  # the composite tidied up its active child


def test_composite_child_success_hands_over_or_succeeds(rig):
    x_done = rig.switch("x_done", False)
    x = rig.toy("x", 8, post=x_done)
    y = rig.toy("y", 6)
    combo = CompositeController(rig.info, "combo", [x, y])
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [combo, fb], "fb")
    sup.tick(rig.sense(0.0))
    rig.flags["x_done"] = True  # x is still the best child: the composite itself has succeeded
    sup.tick(rig.sense(DT))
    assert rig.kinds(2) == [("success", "combo/x"), ("success", "combo")]
    assert sup.active is combo and combo.active is x


def test_every_event_has_the_documented_keys(rig):
    ok = rig.switch("x_ok")
    combo, x, y = _composite(rig, x_perf=ok)
    a_done = rig.switch("a_done", False)
    a = rig.toy("a", 20, post=a_done)
    fb = rig.toy("fb", 1)
    sup = _sup(rig, [a, combo, fb], "fb")
    t = 0.0
    sup.tick(rig.sense(t))
    rig.flags["a_done"] = True
    sup.tick(rig.sense(t := t + DT))
    sup.command("combo")
    sup.tick(rig.sense(t := t + DT))
    rig.flags["x_ok"] = False
    sup.tick(rig.sense(t := t + DT))
    sup.command("a")
    sup.tick(rig.sense(t := t + DT))
    kinds = {e["event"] for e in rig.events}
    assert kinds == {"activate", "success", "command", "preempt", "failure"}
    for e in rig.events:
        assert EVENT_KEYS <= set(e)
        assert e["character"] == "c0"
        assert isinstance(e["t"], float) and isinstance(e["reason"], str) and e["reason"]
        assert e["scores"] is None or isinstance(e["scores"], dict)


# --- the memory of failed attempts, gave-up, space to get up (issue 14 item 4) ----------------------------
def _drive(rig, sup, t0: float, t1: float, ready: str = "ready"):
    """Tick every POLL_INTERVAL_S from t0 to t1; while the fallback is active, ``ready`` (the toys'
    pre-condition) lapses on every other tick, as a real get-up's does while the body settles after a
    failed try, so a failed controller becomes eligible again (rule 3)."""
    n = int(round((t1 - t0) / POLL_INTERVAL_S))
    for i in range(n + 1):
        if sup.active is not None and sup.active is sup.fallback:
            rig.flags[ready] = (i % 2 == 0)
        else:
            rig.flags[ready] = True
        sup.tick(rig.sense(t0 + i * POLL_INTERVAL_S))


def test_routes_that_always_fail_are_switched_then_the_supervisor_gives_up(rig):
    from stuntman.control.attempts import FAILS_PER_STATE

    ready = rig.switch("ready")
    never_ok = rig.switch("never_ok", False)
    a = rig.toy("a", 15, pre=ready, perf=never_ok)  # the preferred route: fails at once, every time
    b = rig.toy("b", 12, pre=ready, perf=never_ok)  # another route whose pre-conditions hold
    fb = rig.toy("fb", 1, pre=Always())
    sup = _sup(rig, [a, b, fb], "fb")
    _drive(rig, sup, 0.0, 30.0)
    seq = [c for e, c in rig.kinds() if e == "activate"]
    # each route twice (a failed route is excluded until its pre-conditions lapse, so they alternate), then
    # both are blocked from this state and nothing but the fallback runs for the remaining ~25 s
    assert sorted(c for c in seq if c != "fb") == ["a"] * FAILS_PER_STATE + ["b"] * FAILS_PER_STATE, seq
    assert seq[-1] == "fb"
    assert a.activations == b.activations == FAILS_PER_STATE <= 3
    gave = [e for e in rig.events if e["event"] == "gave-up"]
    assert len(gave) == 1 and set(gave[0]["blocked"]) == {"a", "b"}
    assert gave[0]["t"] > max(e["t"] for e in rig.events if e["event"] == "failure")
    assert sup.active is fb and sup.gave_up is not None and sup.gave_up["t"] == gave[0]["t"]
    assert "no untried route remains" in sup.gave_up["reason"]
    # the decision log says why: the state each activation started from, and what was blocked
    acts = [e for e in rig.events if e["event"] == "activate"]
    assert all(e["state"] == {"orientation": "upright", "height": "high", "com_over_feet": True, "crowded": False}
               for e in acts)
    assert "similar states" in gave[0]["blocked"]["a"] and "similar states" in gave[0]["blocked"]["b"]
    assert [x.outcome for x in sup.memory.attempts if x.controller != "fb"] == ["failure"] * 4


def test_a_held_state_starts_a_new_episode(rig):
    ready = rig.switch("ready")
    a_ok = rig.switch("a_ok", False)
    a = rig.toy("a", 15, pre=ready, perf=a_ok)
    hold = rig.switch("hold", False)
    bal = rig.toy("bal", 20, pre=hold, post=Always())  # sustaining: reaching its post-condition = held
    fb = rig.toy("fb", 1, pre=Always())
    sup = _sup(rig, [a, bal, fb], "fb")
    _drive(rig, sup, 0.0, 5.0)
    assert a.activations == 2 and sup.memory.blocked("a", sup.memory.attempts[0].state) is not None
    rig.flags["hold"] = True  # something else holds the character (balance again): the memory is cleared
    sup.tick(rig.sense(5.2))
    sup.tick(rig.sense(5.4))
    assert sup.active is bal and sup.memory.empty


@pytest.mark.parametrize("outcome", ["failure", "success"])
def test_memory_bounds_the_activations_of_one_controller_per_episode(outcome):
    from stuntman.control.attempts import ACTIVATIONS_PER_EPISODE, AttemptMemory

    m = AttemptMemory()
    sigs = [("prone", "low", False, False), ("side", "low", False, False), ("supine", "low", False, False),
            ("prone", "low", False, True)]
    for sig in sigs[:ACTIVATIONS_PER_EPISODE]:
        assert m.blocked("x", sig) is None
        m.end(m.start("x", 0.0, sig), outcome, 1.0)
    assert "since the last held state" in m.blocked("x", sigs[-1])  # a new state does not reopen it
    assert m.blocked("y", sigs[-1]) is None
    for _ in range(5):  # the fallback's activations are not counted
        m.start("fb", 0.0, sigs[0], counted=False)
    assert m.blocked("fb", sigs[0]) is None
    m.reset()
    assert m.empty and m.blocked("x", sigs[0]) is None and len(m.attempts) == ACTIVATIONS_PER_EPISODE + 5


class _TwoSkeletons:
    """Two standing skeletons ``gap_x_m`` apart along x (pelvis to pelvis), with their sensors."""

    def __init__(self, gap_x_m: float):
        self.world = World([CharacterConfig("skeleton3d", "me"), CharacterConfig("skeleton3d", "other", x=gap_x_m)])
        self.world.reset()
        self.suite = SensorSuite(self.world)

    def sense(self, t: float):
        self.world.data.time = t
        mujoco.mj_forward(self.world.model, self.world.data)
        return self.suite.update()


@pytest.mark.parametrize("gap_x_m, in_the_way", [(0.25, True), (3.0, False)])
def test_space_clear_sees_another_character_in_the_way(gap_x_m, in_the_way):
    from stuntman.control.conditions import space_clear

    w = _TwoSkeletons(gap_x_m)
    me, other = w.sense(0.0)
    assert [o.character.name for o in me.others_in_the_way(0.3)] == (["other"] if in_the_way else [])
    assert space_clear(0.3).holds(me) is (not in_the_way)
    assert [o.character.name for o in other.others_in_the_way(0.3)] == (["me"] if in_the_way else [])
    # the memory's state signature tells a crowded state from a free one (a route that failed against
    # another body may be tried again once it has room)
    from stuntman.control.attempts import state_signature

    assert state_signature(me)[3] is in_the_way


def test_one_character_alone_always_has_space(rig):
    from stuntman.control.conditions import space_clear

    assert rig.sense(0.0).others == () and space_clear(10.0).holds(rig.sense(0.0))


def _space_rig():
    """Two skeletons 0.25 m apart; the first one's supervisor with a get-up needing 0.3 m of space (score 12)
    and a fallback: (world, supervisor, get-up, fallback, the event list)."""
    w = _TwoSkeletons(0.25)
    info = w.world.characters[0].info
    getup = type("Toy_getup", (Toy,), {"name": "getup", "weight": 12, "pre": Always(), "post": NEVER,
                                       "perf": Always(), "space_clearance_m": 0.3})(info)
    fb = type("Toy_fb", (Toy,), {"name": "fb", "weight": 1, "pre": Always(), "post": NEVER,
                                 "perf": Always()})(info)
    events = []
    sup = Supervisor("me", [getup, fb], fallback="fb", sink=events.append)
    return w, sup, getup, fb, events


def test_a_get_up_waits_for_space_and_starts_when_it_clears():
    w, sup, getup, fb, events = _space_rig()
    # the other body is marked as moving (its sensed rest is what the deadlock rule reads), so the wait
    # stays a wait however long it lasts
    me, other = w.sense(0.0)
    other._at_rest = False  # the other is moving this tick
    sup.tick(me)
    assert sup.active is fb and [e["event"] for e in events] == ["wait", "activate"]
    assert "waiting for space: other within 0.3 m" in events[0]["reason"]
    assert events[1]["scores"]["getup"] == 0 and "getup" in events[1]["blocked"]
    # still in the way: keeps waiting (one wait event, no activation) while the other moves
    for k in range(1, 20):
        me, other = w.sense(k * POLL_INTERVAL_S)
        other._at_rest = False
        sup.tick(me)
    assert sup.active is fb and getup.activations == 0 and [e["event"] for e in events].count("wait") == 1
    # the way clears (the other is moved 3 m away): the route starts
    w.world.data.qpos[w.world.characters[1].root_qslice.start] += 3.0
    me, other = w.sense(2.0)
    sup.tick(me)
    assert sup.active is getup and events[-1]["event"] == "activate"


def test_a_wait_nothing_can_end_is_released_after_space_wait():
    from stuntman.control.supervisor import SPACE_WAIT_S

    w, sup, getup, fb, events = _space_rig()
    t = 0.0
    while sup.active is not getup and t < 2 * SPACE_WAIT_S:
        me, _ = w.sense(t)  # both bodies are at rest (nothing moves in this world)
        sup.tick(me)
        t += POLL_INTERVAL_S
    released = [e for e in events if e["event"] == "wait" and "attempting anyway" in e["reason"]]
    assert sup.active is getup and len(released) == 1
    assert SPACE_WAIT_S - 1e-6 <= released[0]["t"] <= SPACE_WAIT_S + 2 * POLL_INTERVAL_S
