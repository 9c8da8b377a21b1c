"""Lockstep bookkeeping on the wall clock (docs/design.md#lockstep), without ROS.

:class:`AnswerBook` tracks who must answer the open step, who has, and who is unresponsive
(steps 2-3: a dead agent is given up after a timeout, so it never deadlocks the run).
:class:`ProgressGate` keeps the simulator at most ``window`` steps ahead of every extra
participant (step 4: a recorder never drops anything). Wall times are passed in, so both are
deterministic to test.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Collection, Iterable


@dataclass
class Poll:
    """What a periodic check found.

    :param unresponsive: (who, why) newly given up.
    :param resend: agents whose step messages should be published again now.
    """

    unresponsive: list[tuple[int | str, str]] = field(default_factory=list)
    resend: list[int] = field(default_factory=list)


START_RESEND_S = 0.05
"""Re-send period of the steps opened in the first :data:`START_WINDOW_S` of a run [s]. The
start gate sees every agent's endpoints from the simulator's side; an agent's best-effort
readers may match the simulator's writers just after step 0 went out (or the simulator's cmd
reader its writer), and while the run's other participants still discover each other a few
samples more were lost (docs/design.md#qos). A re-send after 50 ms instead of resend_s keeps
such a loss from stalling the start."""
START_WINDOW_S = 2.0
"""Wall seconds after the first step during which steps are re-sent every START_RESEND_S [s]
(then every resend_s, also a step 0 that is still open: 20 re-sends per second to a deaf agent
for the seconds of its restart were load on a start that is short of CPU already)."""


class AnswerBook:
    """Who has answered the open step, and who is unresponsive.

    A live agent is waited for; an unresponsive one is not (the world holds its last command)
    until it answers a step again.

    An agent that has not answered any step yet is still starting: it is waited for up to
    ``first_timeout_s``, also when its command publisher leaves the graph, so that a launcher
    can replace a process that came up deaf while step 0 is still open (docs/faults.md#deaf-start).

    :param agent_ids: every agent that answers steps.
    :param timeout_s: wall seconds a live agent may leave a step unanswered [s].
    :param resend_s: wall period of re-publishing a step to agents that have not answered [s]
        (in the first :data:`START_WINDOW_S`: the shorter of this and :data:`START_RESEND_S`).
    :param first_timeout_s: the same for an agent that has answered no step yet (default
        ``timeout_s``) [s].
    """

    def __init__(self, agent_ids: Iterable[int], timeout_s: float, resend_s: float,
                 first_timeout_s: float | None = None) -> None:
        self.agent_ids = tuple(sorted(agent_ids))
        self.timeout_s = timeout_s
        self.first_timeout_s = timeout_s if first_timeout_s is None else first_timeout_s
        self.resend_s = resend_s
        self._ever_answered: set[int] = set()
        self._first_opened_at: float | None = None
        self.unresponsive: set[int] = set()
        self.ever_unresponsive: set[int] = set()
        self._answered: set[int] = set()
        self._opened_at = 0.0
        self._resent_at = 0.0

    def open(self, now: float) -> None:
        """A new step was published at wall time ``now``: nobody has answered it yet."""
        self._answered.clear()
        self._opened_at = self._resent_at = now
        if self._first_opened_at is None:
            self._first_opened_at = now

    @property
    def resend_period_s(self) -> float:
        """The open step's re-send period [s]: short until START_WINDOW_S after the first step,
        also for a step that stays open past it (step 0 while a deaf agent is restarted)."""
        first = self._first_opened_at
        starting = first is not None and self._resent_at - first < START_WINDOW_S
        return min(self.resend_s, START_RESEND_S) if starting else self.resend_s

    def answer(self, agent_id: int, current: bool) -> tuple[bool, bool]:
        """Agent ``agent_id`` sent a command.

        An unresponsive agent is live again only once it answers the open step: one that
        answers old steps only is still behind, and waiting for it again would stall every
        step by the timeout.

        :param current: the command answers the open step (else it is old or repeated).
        :returns: (counts: the command is this step's first answer, revived: the agent was
            unresponsive and is live again).
        """
        if not current:
            return False, False
        revived = agent_id in self.unresponsive
        self.unresponsive.discard(agent_id)
        counts = agent_id not in self._answered
        self._answered.add(agent_id)
        self._ever_answered.add(agent_id)
        return counts, revived

    def give_up(self, agent_id: int) -> bool:
        """Stop waiting for ``agent_id`` now (its process is known to be gone).

        :returns: True if it was live until now.
        """
        if agent_id in self.unresponsive:
            return False
        self.unresponsive.add(agent_id)
        self.ever_unresponsive.add(agent_id)
        return True

    def waiting(self) -> list[int]:
        """Live agents that have not answered the open step."""
        return [i for i in self.agent_ids if i not in self._answered and i not in self.unresponsive]

    def complete(self) -> bool:
        """Every live agent has answered the open step."""
        answered, unresponsive = self._answered, self.unresponsive
        return all(i in answered or i in unresponsive for i in self.agent_ids)

    def poll(self, now: float, disconnected: Collection[int] = ()) -> Poll:
        """Give up on agents that timed out or left the graph; say whom to re-send the step to.

        :param now: wall time [s].
        :param disconnected: agents whose command publisher is gone from the graph.
        :returns: the newly unresponsive agents and the agents to re-send to.
        """
        result = Poll()
        for agent_id in self.waiting():
            # Before its first answer, a publisher that leaves is a process being replaced (the
            # launcher reports a real exit on its own): the first timeout still applies.
            if agent_id in disconnected and agent_id in self._ever_answered:
                reason = "its cmd publisher left the graph"
            elif now - self._opened_at >= (timeout := self.timeout_s if agent_id in self._ever_answered
                                           else self.first_timeout_s):
                reason = f"no answer for {timeout:g} s"
            else:
                continue
            self.unresponsive.add(agent_id)
            self.ever_unresponsive.add(agent_id)
            result.unresponsive.append((agent_id, reason))
        waiting = self.waiting()
        if waiting and now - self._resent_at >= self.resend_period_s:
            self._resent_at = now
            result.resend = waiting
        return result


class ProgressGate:
    """Extra lockstep participants' reported progress (docs/design.md#lockstep, step 3).

    Progress is a step index: the newest step a participant reports having handled. A
    participant that holds the simulator back for ``timeout_s`` without progress, or whose
    progress publisher leaves the graph, is given up (so a dead recorder cannot hang a run)
    until it reports progress again.

    :param names: the participants.
    :param window: how many steps the simulator may run ahead of a participant.
    :param timeout_s: wall seconds a participant may block the simulator [s].
    """

    def __init__(self, names: Iterable[str], window: int, timeout_s: float) -> None:
        self.names = tuple(names)
        self.window = window
        self.timeout_s = timeout_s
        self.progress: dict[str, int | None] = {name: None for name in self.names}
        self.unresponsive: set[str] = set()
        self._blocked_since: dict[str, float] = {}

    def report(self, name: str, step: int) -> bool:
        """Participant ``name`` reports ``step``.

        Only progress counts: a heartbeat repeating the same step neither resets its timeout
        nor brings an unresponsive participant back.

        :returns: True if it was unresponsive and is live again.
        """
        previous = self.progress[name]
        if previous is not None and step <= previous:
            return False
        self.progress[name] = step
        self._blocked_since.pop(name, None)
        revived = name in self.unresponsive
        self.unresponsive.discard(name)
        return revived

    def missing(self) -> list[str]:
        """Participants that have not reported yet (readiness, docs/design.md#lockstep step 5)."""
        return [name for name in self.names if self.progress[name] is None]

    def _blocking(self, required: int) -> list[str]:
        return [name for name in self.names if name not in self.unresponsive
                and ((progress := self.progress[name]) is None or progress < required)]

    def allows(self, required: int) -> bool:
        """Every live participant has reported at least step ``required``."""
        return not self._blocking(required)

    def ahead_limit(self, step: int) -> int:
        """The progress a participant needs before the simulator may publish ``step``."""
        return step - self.window

    def poll(self, now: float, required: int, disconnected: Collection[str] = ()) -> Poll:
        """Give up on participants that block ``required`` for too long or left the graph.

        :param now: wall time [s].
        :param required: the progress the simulator waits for.
        :param disconnected: participants whose progress publisher is gone.
        :returns: the newly unresponsive participants.
        """
        result = Poll()
        for name in self._blocking(required):
            since = self._blocked_since.setdefault(name, now)
            if name in disconnected:
                reason = "its progress publisher left the graph"
            elif now - since >= self.timeout_s:
                reason = f"no progress for {self.timeout_s:g} s"
            else:
                continue
            self.unresponsive.add(name)
            result.unresponsive.append((name, reason))
        return result
