"""The supervisor: arbitration among a pool of controllers (paper section 3.1, Fig. 2; section 5.1.4).

Rules, in the order they are checked on every control tick:

1. A pending user command forces arbitration with the goal set to that command: every controller is
   scored with ``preconditions(s, goal)``, and the commanded controller's score is raised by
   ``COMMAND_BOOST`` if it is above 0. A commanded controller that scores 0 is refused (logged with the
   conditions that failed) and the active controller continues. If the winner is not the active
   controller, the active one is preempted.
2. No active controller: arbitrate (highest score wins).
3. The active controller's expected performance fails: log ``failure``, deactivate it, arbitrate with that
   controller excluded. A controller that ended (failed, or finished a transition) becomes eligible
   again only after its pre-conditions have lapsed once, so nothing flaps between it and the fallback.
4. Its post-conditions hold for the first time since activation: log ``success``. A *transition*
   controller (``sustaining = False``: a fall, a step, a get-up) is then done: it is deactivated and the
   pool arbitrates without it. A *sustaining* controller (balance, sit: paper 3.5) keeps control,
   "holding" its post-condition, and the supervisor polls the pool every ``POLL_INTERVAL_S`` while it
   holds; a different controller takes over only if it scores strictly higher than the holder (which
   counts with at least its weight: it is running and has not failed).
5. While the fallback is active the pool is polled too, so a controller whose pre-conditions come to
   hold (a protective fall once the body tips far enough) takes over from it.

Ties are broken by pool order (first wins), so runs are deterministic. If nothing scores above 0 the
``fallback`` controller takes over. Every decision is logged with the time, all scores, the winner and
the reason.

Eligibility (issue 14, "get-ups that never loop"). The integer-score rule stays the paper's; rules 6 and
7 only remove controllers from it (their score is set to 0 for this decision, and the ``activate`` event
lists them under ``blocked`` with the reason). They apply whenever the pool is scored (rules 2-5), not to
a user command (rule 1), and never to the fallback.

6. Memory of attempts (``control.attempts``). Every activation is recorded with the *state signature* it
   started from (orientation: upright, supine, prone, side or inverted; pelvis height band: low, mid or
   high; COM over the feet or not; another character in the way or not: ``crowded``; also logged as
   ``state`` in the ``activate`` event) and its outcome
   (success, failure, or ended when preempted or handed over). A controller that failed
   ``FAILS_PER_STATE`` (2) times from states with the same signature is not chosen again from such a
   state, and one activated ``ACTIVATIONS_PER_EPISODE`` (3) times, whatever the outcomes, is not chosen
   again at all, until the episode ends: a sustaining controller other than the fallback reaches its post-condition (the character
   is held again: balance, sit). So a route that cannot work from where its failure leaves the body gives
   way to another route whose pre-conditions hold (prone-to-standing that fails twice from prone lying:
   rollover, supine-to-standing or kip once the body lies otherwise), and no controller is activated more
   than 3 times in one fall (the check of issue 14).
7. Space to get up. A controller with ``space_clearance_m`` (the 3D get-ups: rollover, prone-to-standing,
   prone-to-all-fours, supine-to-standing, kip) is not started while another character is in its way
   (``conditions.space_clear``: touching it, or with a body's centre of mass within that distance of one
   of its own). It waits: a ``wait`` event when the wait starts, and it is chosen once the way is clear.
   A wait that nothing can end (this body and every body in its way have been at rest ``SPACE_WAIT_S``,
   3 s: nobody is going to move) is ended: the route is attempted (a second ``wait`` event says so), its
   own movement being the only thing left that can change the situation, and its outcome goes into the
   memory of rule 6 like any other.
8. Gave-up. While the fallback holds, nothing is eligible and some controller is blocked by rule 6 from
   the current state (a route that was tried from here and failed), once the body has been at rest
   ``GIVE_UP_REST_S`` (2 s) the supervisor logs ``gave-up`` (event: the reason, ``blocked``, ``state``)
   once per episode and keeps the fallback: the character stays down instead of retrying forever. The last
   gave-up of the run is ``Supervisor.gave_up`` (``summary.json``: ``characters.<name>.gave_up``, null if
   none; ``resumed_t`` is added if a route is chosen afterwards because the state changed). A pool with
   no get-up route at all (``falls``, ``stand-2d``) never gives up: it was never trying to rise.

Runs in which no controller fails twice within one episode and no get-up waits for space make the same
decisions with or without rules 6-8.

Arbitration by predicted success (``arbitration="success"``; the default ``"score"`` is the paper's): where
several controllers that serve the same goal (``serves``: a controller's goal, by default its own name; a
learned policy serves the goal of its hand-written counterpart) score above 0 and the integer rule picks
one of them, the one with the highest calibrated success probability for the current state
(``success_probability(s)``, from ``stuntman.learn.success``) is chosen instead (ties: pool order). If any of
them has no probability there (no model, or outside its sampled domain), the integer rule stands. The
``activate`` event then records ``arbitration`` and ``success_probabilities``.
"""

from __future__ import annotations

from typing import Callable

from stuntman.control.attempts import AttemptMemory, signature_dict, state_signature
from stuntman.control.conditions import space_clear
from stuntman.control.controller import Command, Controller, Goal

COMMAND_BOOST = 20
ARBITRATIONS = ("score", "success")
POLL_INTERVAL_S = 0.1
SCORE_SAMPLE_S = 0.1  # every controller's score is sampled this often for the record (score plots)
GIVE_UP_REST_S = 2.0  # gave-up: at rest this long under the fallback, nothing eligible, a route blocked by memory
SPACE_WAIT_S = 3.0  # a wait for space ends once this body and every body in its way have been at rest this long

EventSink = Callable[[dict], None]


def score_pool(pool: list[Controller], s, goal: Goal | None, exclude: set[str] = frozenset(),
               boost: str | None = None) -> dict[str, int]:
    """Scores of every controller (excluded ones score 0; the boosted one gets COMMAND_BOOST on top)."""
    scores = {}
    for c in pool:
        v = 0 if c.name in exclude else int(c.preconditions(s, goal))
        if boost is not None and c.name == boost and v > 0:
            v += COMMAND_BOOST
        scores[c.name] = v
    return scores


def serves(c: Controller) -> str:
    """The goal a controller serves: its ``serves`` attribute (a learned policy names its hand-written
    counterpart), else its own name."""
    return getattr(c, "serves", None) or c.name


def rank_by_success(pool: list[Controller], scores: dict[str, int], winner: Controller | None,
                    s) -> tuple[Controller | None, dict[str, float | None] | None]:
    """Among the controllers scoring above 0 that serve ``winner``'s goal, the one with the highest
    success probability now (ties: pool order), and every such controller's probability (None: unknown).
    With fewer than two such controllers, or any probability unknown, ``winner`` stands."""
    if winner is None:
        return None, None
    goal = serves(winner)
    rivals = [c for c in pool if scores[c.name] > 0 and serves(c) == goal]
    if len(rivals) < 2:
        return winner, None
    probs = {}
    for c in rivals:
        f = getattr(c, "success_probability", None)
        probs[c.name] = None if f is None else f(s)
    if any(p is None for p in probs.values()):
        return winner, probs
    best = max(rivals, key=lambda c: probs[c.name])  # max keeps the first of equals: pool order
    return best, probs


def pick(pool: list[Controller], scores: dict[str, int]) -> Controller | None:
    """Highest score, ties broken by pool order; None if nothing scores above 0."""
    best, best_v = None, 0
    for c in pool:
        if scores[c.name] > best_v:
            best, best_v = c, scores[c.name]
    return best


class Supervisor:
    """Arbitrates the controller pool of one character. Call ``tick(sensors)`` once per control tick."""

    def __init__(self, character: str, pool: list[Controller], fallback: str = "default",
                 sink: EventSink | None = None, arbitration: str = "score"):
        if arbitration not in ARBITRATIONS:
            raise ValueError(f"unknown arbitration {arbitration!r}; valid: {', '.join(ARBITRATIONS)}")
        self.arbitration = arbitration
        names = [c.name for c in pool]
        if len(set(names)) != len(names):
            raise ValueError(f"controller names in a pool must be unique: {names}")
        if fallback not in names:
            raise ValueError(f"fallback {fallback!r} is not in the pool ({', '.join(names)})")
        self.character = character
        self.pool = list(pool)
        self.by_name = {c.name: c for c in pool}
        self.fallback = self.by_name[fallback]
        self.sink = sink or (lambda e: None)
        for c in self.pool:
            c.log = self._child_log
        self.active: Controller | None = None
        self.active_since = 0.0
        self.goal = Goal()
        self.succeeded = False
        self._next_poll = 0.0
        self._ended: set[str] = set()  # ended controllers not yet eligible again (see _poll)
        self._pending: Goal | None = None
        self.sequence: list[str] = []
        self.score_times: list[float] = []
        self.score_history: list[list[int]] = []  # rows in pool order, sampled every SCORE_SAMPLE_S
        self._next_sample = 0.0
        self.memory = AttemptMemory()  # activations, their start states and outcomes (rule 6)
        self._attempt = None  # the active controller's Attempt
        # rule 7: the space condition of every get-up route (controllers with ``space_clearance_m``)
        self._space = {c.name: space_clear(c.space_clearance_m) for c in pool
                       if getattr(c, "space_clearance_m", None) is not None}
        self._waiting: set[str] = set()  # routes now waiting for space (a "wait" event was logged)
        self._deadlock_since: float | None = None  # since when a waiting body and what is in its way are at rest
        self._released: set[str] = set()  # routes released from a wait nothing can end (logged once)
        self.gave_up: dict | None = None  # rule 8: the last gave-up of the run (summary.json ``gave_up``)
        self._gave_up_episode = False  # gave-up was logged in this episode
        self._still_since: float | None = None  # since when the fallback holds a body at rest with nothing eligible
        # the last poll's scores (time, goal, holder, scores) before the poll's own changes, for the score sample
        # of the same tick (_poll)
        self._polled: tuple | None = None

    # --- commands ---------------------------------------------------------------------------------
    @property
    def controller_names(self) -> list[str]:
        return [c.name for c in self.pool]

    @property
    def command_words(self) -> list[str]:
        """Controller names plus the words some controller accepts while active (e.g. "stop")."""
        words = list(self.controller_names)
        for c in self.pool:
            words += [w for w in c.accepts if w not in words]
        return words

    def command(self, name: str, args: tuple[str, ...] = ()) -> None:
        """Queue a user command naming a controller (or a word the active controller accepts); it takes
        effect on the next tick."""
        if name not in self.command_words:
            raise ValueError(f"unknown command {name!r} for {self.character}; valid: "
                             f"{', '.join(self.command_words)}")
        self._pending = Goal(name, tuple(args))

    # --- logging ----------------------------------------------------------------------------------
    def _emit(self, t: float, event: str, controller: str | None, reason: str,
              scores: dict[str, int] | None = None, **extra) -> None:
        e = {"t": round(t, 4), "character": self.character, "event": event, "controller": controller,
             "scores": scores, "reason": reason}
        e.update(extra)
        self.sink(e)

    def _child_log(self, t: float, event: str, controller: str, reason: str, scores=None) -> None:
        self._emit(t, event, controller, reason, scores)

    # --- the arbitration step ---------------------------------------------------------------------
    def _pick(self, s, scores: dict[str, int]) -> tuple[Controller | None, dict]:
        """The integer rule's winner, re-ranked by predicted success under ``arbitration="success"``;
        returns it with the extra fields for the ``activate`` event."""
        winner = pick(self.pool, scores)
        if self.arbitration != "success":
            return winner, {}
        ranked, probs = rank_by_success(self.pool, scores, winner, s)
        if probs is None:
            return winner, {}
        return ranked, {"arbitration": "success",
                        "success_probabilities": {k: None if p is None else round(float(p), 4)
                                                  for k, p in probs.items()}}

    def _activate(self, c: Controller, s, scores: dict[str, int], reason: str, blocked: dict | None = None,
                  **ranking) -> None:
        self.active = c
        self.active_since = s.t
        self.succeeded = False
        self.sequence.append(c.name)
        sig = state_signature(s)
        self._attempt = self.memory.start(c.name, s.t, sig, counted=c is not self.fallback)
        self._still_since = self._deadlock_since = None
        self._released.clear()
        if self.gave_up is not None and self._gave_up_episode and c is not self.fallback \
                and "resumed_t" not in self.gave_up:
            self.gave_up["resumed_t"] = round(s.t, 4)
        # every controller's named pre-conditions at this decision, so `stuntman explain` can say why
        conditions = {x.name: x.explain_pre(s, self.goal) for x in self.pool}
        extra = {}
        learned = [{"controller": x.name, "analytic": q[1], "learned": q[2], "margin": round(float(q[3]), 3)}
                   for x in self.pool if (q := getattr(x, "last_query", None)) is not None and q[0] == s.t
                   and q[1] != q[2]]
        if learned:  # the SVM refined the analytic answer at this decision (paper 6.3)
            extra["learned_disagreements"] = learned
        extra.update(ranking)
        extra["state"] = signature_dict(sig)
        if blocked:
            extra["blocked"] = blocked
        self._emit(s.t, "activate", c.name, reason, scores, conditions=conditions, **extra)
        c.goal = self.goal  # the command (and its arguments, e.g. "walk 20") the controller was chosen for
        c.on_activate(s)  # after the event: composites log their first child after themselves

    def _deactivate(self, s) -> None:
        self.memory.end(self._attempt, "ended", s.t)  # no-op if a success or failure already closed it
        self._attempt = None
        if self.active is not None:
            self.active.on_deactivate(s)
            if self.goal.command == self.active.name:
                self.goal = Goal()
        self.active = None

    def _arbitrate(self, s, reason: str, exclude: set[str] = frozenset(), boost: str | None = None) -> None:
        scores = score_pool(self.pool, s, self.goal, exclude, boost)
        blocked = self._filter(s, scores)
        winner, ranking = self._pick(s, scores)
        if winner is None:
            winner, reason = self.fallback, reason + "; no controller scored above 0: fallback"
        self._activate(winner, s, scores, reason, blocked, **ranking)

    # --- eligibility: the memory of failed attempts and the space to get up (rules 6-8) ----------------
    def _filter(self, s, scores: dict[str, int]) -> dict[str, str]:
        """Set to 0 the scores of controllers that are not eligible now although their pre-conditions hold:
        blocked by the memory of failed attempts (rule 6) or waiting for space (rule 7). Returns
        {name: why}. Logs ``wait`` when a route starts waiting for space."""
        blocked: dict[str, str] = {}
        if self.memory.empty and not self._space:
            return blocked
        sig = None
        for c in self.pool:
            name = c.name
            if scores[name] <= 0 or c is self.fallback:
                continue
            if not self.memory.empty:
                if sig is None:
                    sig = state_signature(s)
                why = self.memory.blocked(name, sig)
                if why is not None:
                    scores[name], blocked[name] = 0, why
                    continue
            cond = self._space.get(name)
            if cond is not None and s.others:
                others = s.others_in_the_way(c.space_clearance_m)
                if others and not self._deadlocked(s, others):
                    scores[name] = 0
                    who = ", ".join(o.character.name for o in others)
                    blocked[name] = f"waiting for space: {who} within {c.space_clearance_m:g} m"
                    if name not in self._waiting:
                        self._waiting.add(name)
                        self._emit(s.t, "wait", name, blocked[name] + f" ({cond.label} fails)")
                    continue
                if not others:
                    self._deadlock_since = None
                    self._released.clear()
                elif name not in self._released:  # a wait nothing can end: the route's own movement is the way out
                    self._released.add(name)
                    self._emit(s.t, "wait", name, f"the way stays blocked by {', '.join(o.character.name for o in others)}"
                               f" and nothing has moved for {SPACE_WAIT_S:g} s: attempting anyway")
            self._waiting.discard(name)
        return blocked

    def _deadlocked(self, s, others: list) -> bool:
        """Whether this body and every body in its way have been at rest for ``SPACE_WAIT_S`` (rule 7)."""
        if not (s.at_rest and all(o.at_rest for o in others)):
            self._deadlock_since = None
            return False
        if self._deadlock_since is None:
            self._deadlock_since = s.t
        return s.t - self._deadlock_since >= SPACE_WAIT_S - 1e-9

    def _check_gave_up(self, s) -> None:
        """Rule 8: under the fallback with nothing eligible, log ``gave-up`` once per episode when the body
        has been at rest ``GIVE_UP_REST_S`` and some controller is blocked by the memory of its failures
        from this state (a route that was tried and failed; the others do not apply here)."""
        if self._gave_up_episode or self.memory.empty:
            return
        sig = state_signature(s)
        why = {c.name: w for c in self.pool if c is not self.fallback
               and (w := self.memory.blocked(c.name, sig)) is not None}
        if not why or not s.at_rest:
            self._still_since = None
            return
        if self._still_since is None:
            self._still_since = s.t
        if s.t - self._still_since < GIVE_UP_REST_S - 1e-9:
            return
        reason = "no untried route remains: " + "; ".join(f"{k} {v}" for k, v in why.items())
        self._gave_up_episode = True
        self.gave_up = {"t": round(s.t, 4), "reason": reason, "blocked": why, "state": signature_dict(sig),
                        "controller": self.fallback.name}
        self._emit(s.t, "gave-up", self.fallback.name, reason, blocked=why, state=self.gave_up["state"])

    def _new_episode(self) -> None:
        """A sustaining controller other than the fallback holds its post-condition: forget the failures."""
        self.memory.reset()
        self._gave_up_episode = False

    def tick(self, s) -> Command:
        t = s.t
        if self._pending is not None:
            self._handle_command(s, self._pending)
            self._pending = None
        if self.active is None:
            self._arbitrate(s, "no active controller")
        if self._ended:  # an ended controller becomes eligible again once its pre-conditions have lapsed
            for name in [n for n in self._ended if self.by_name[n].preconditions(s, self.goal) == 0]:
                self._ended.discard(name)
        a = self.active
        a.pre_tick(s, t - self.active_since)
        if not a.expected_performance(s, t - self.active_since):
            self._emit(t, "failure", a.name, a.why_failed(s, t - self.active_since))
            self.memory.end(self._attempt, "failure", t)
            self._deactivate(s)
            self._ended.add(a.name)
            self._arbitrate(s, f"after failure of {a.name}", exclude=set(self._ended))
        elif not self.succeeded and a.postconditions(s):
            self.succeeded = True
            self._emit(t, "success", a.name, a.explain_post(s))
            self.memory.end(self._attempt, "success", t)
            if a.sustaining and a is not self.fallback:
                self._new_episode()
            if a.sustaining:
                self._poll(s, f"after success of {a.name}")
            else:  # a transition controller is done: hand over, as if it were not in the pool
                self._deactivate(s)
                self._ended.add(a.name)
                self._arbitrate(s, f"after success of {a.name}", exclude=set(self._ended))
        elif (self.succeeded or a is self.fallback) and t >= self._next_poll:
            what = "holds its post-condition" if self.succeeded else "is the fallback"
            self._poll(s, f"poll while {a.name} {what}")
        if t >= self._next_sample:
            self._next_sample = t + SCORE_SAMPLE_S - 1e-9
            polled = self._polled
            if polled is not None and polled[0] == t and polled[1] is self.goal and polled[2] is self.active:
                scores = polled[3]  # this tick's poll scored the same pool, state and goal, and changed nothing
            else:
                scores = score_pool(self.pool, s, self.goal)
            self.score_times.append(t)
            self.score_history.append([scores[c.name] for c in self.pool])
        return self.active.step(s)

    def _poll(self, s, reason: str) -> None:
        """Arbitrate as if no controller were active; the holder keeps control unless beaten."""
        self._next_poll = s.t + POLL_INTERVAL_S
        holder = self.active
        scores = score_pool(self.pool, s, self.goal)
        # the score sample of this tick reuses these if the poll changes nothing; only where scoring has no side
        # effects (no controller's ``preconditions`` replaced per instance, as a learned pre-condition is: it
        # logs its disagreements)
        if all("preconditions" not in vars(c) for c in self.pool):
            self._polled = (s.t, self.goal, holder, dict(scores))
        # a controller that just ended (failed, or finished a transition) is eligible again only once its
        # pre-conditions have lapsed (checked every tick, see tick()): no flapping with the fallback
        for name in self._ended:
            scores[name] = 0
        blocked = self._filter(s, scores)
        winner, ranking = self._pick(s, scores)
        if holder is self.fallback and (winner is None or winner is holder):
            self._check_gave_up(s)
        if winner is None or winner is holder:
            return
        # The holder is running and has not failed, so it counts with its full weight even if its
        # pre-conditions dip (e.g. during an absorbed push); only a strictly better controller wins.
        if scores[winner.name] <= max(scores[holder.name], holder.weight):
            return
        self._deactivate(s)
        self._activate(winner, s, scores, reason, blocked, **ranking)

    def _handle_command(self, s, goal: Goal) -> None:
        name = goal.command
        if name not in self.by_name:  # a message for the active controller
            if self.active is not None and name in self.active.accepts:
                self._emit(s.t, "command", self.active.name, f"{name!r} passed to the active controller")
                self.active.on_command(name, goal.args)
            else:
                self._emit(s.t, "command", None, f"refused: {name!r} is not accepted by the active controller "
                           f"({self.active.name if self.active else 'none'})")
            return
        target = self.by_name[name]
        if self.active is target:
            self._emit(s.t, "command", name, "already active")
            return
        scores = score_pool(self.pool, s, goal, boost=name)
        if scores[name] <= 0:
            failed = target.pre.failed(s, goal)
            self._emit(s.t, "command", name, "refused: pre-conditions failed: " + ", ".join(failed), scores)
            return
        self._emit(s.t, "command", name, "accepted", scores)
        self.goal = goal
        winner = pick(self.pool, scores)
        if winner is self.active:
            return
        if self.active is not None:
            self._emit(s.t, "preempt", self.active.name, f"command {name}", scores)
            self._deactivate(s)
            self.goal = goal
        self._activate(winner, s, scores, f"command {name}")
