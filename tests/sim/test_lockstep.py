"""Lockstep bookkeeping: answers, unresponsive agents, re-sends, and the participants' window."""
from __future__ import annotations

from hetform_sim.lockstep import AnswerBook, ProgressGate


def test_a_step_is_complete_once_every_live_agent_answered_it():
    book = AnswerBook([2, 0, 1], timeout_s=5.0, resend_s=0.5)
    book.open(now=0.0)
    assert book.waiting() == [0, 1, 2] and not book.complete()
    assert book.answer(1, current=True) == (True, False)
    assert book.answer(1, current=True) == (False, False)   # a duplicate counts once
    assert book.answer(0, current=False) == (False, False)  # an old stamp does not count
    assert book.waiting() == [0, 2]
    book.answer(0, True)
    book.answer(2, True)
    assert book.complete()
    book.open(now=0.3)
    assert book.waiting() == [0, 1, 2]


def test_re_sends_go_to_the_silent_agents_once_per_period():
    book = AnswerBook([0, 1], timeout_s=5.0, resend_s=0.5)
    book.open(-2.0)  # steps of the first 2 s are re-sent sooner (next test)
    book.open(0.0)
    book.answer(0, True)
    assert book.poll(0.4).resend == []
    assert book.poll(0.5).resend == [1]
    assert book.poll(0.9).resend == []
    assert book.poll(1.0).resend == [1]


def test_a_silent_agent_is_given_up_after_the_timeout_and_taken_back_when_it_answers():
    book = AnswerBook([0, 1], timeout_s=2.0, resend_s=0.5)
    book.open(0.0)
    book.answer(0, True)
    assert book.poll(1.9).unresponsive == []
    poll = book.poll(2.0)
    assert poll.unresponsive == [(1, "no answer for 2 s")] and poll.resend == []
    assert book.complete() and book.unresponsive == {1}
    book.open(2.1)
    assert book.waiting() == [0]
    # Answering an old step does not bring it back: it is still behind.
    assert book.answer(1, current=False) == (False, False)
    assert book.unresponsive == {1}
    assert book.answer(1, current=True) == (True, True)
    assert book.unresponsive == set() and book.ever_unresponsive == {1}
    book.open(2.4)
    assert book.waiting() == [0, 1]
    assert book.poll(4.3).unresponsive == [] and book.poll(4.4).unresponsive == [(0, "no answer for 2 s"),
                                                                                 (1, "no answer for 2 s")]


def test_an_agent_that_never_answered_is_waited_for_up_to_the_first_timeout():
    book = AnswerBook([0, 1], timeout_s=2.0, resend_s=0.5, first_timeout_s=10.0)
    book.open(0.0)
    book.answer(0, True)
    assert book.poll(9.9, disconnected=[1]).unresponsive == []  # still starting (or being replaced)
    assert book.poll(10.0).unresponsive == [(1, "no answer for 10 s")]
    assert book.answer(1, True) == (True, True)
    book.open(11.0)
    assert book.poll(13.0).unresponsive == [(0, "no answer for 2 s"), (1, "no answer for 2 s")]


def test_an_agent_whose_publisher_left_is_given_up_at_once():
    book = AnswerBook([0, 1, 2], timeout_s=60.0, resend_s=0.5)
    book.open(0.0)
    for agent in (0, 1, 2):
        book.answer(agent, True)
    book.open(0.01)
    book.answer(2, True)
    poll = book.poll(0.02, disconnected=[1, 2])
    assert poll.unresponsive == [(1, "its cmd publisher left the graph")]
    assert book.waiting() == [0]


def test_an_agent_whose_process_ended_is_given_up_at_once_and_revives_by_answering():
    book = AnswerBook([0, 1], timeout_s=60.0, resend_s=0.5)
    book.open(0.0)
    assert book.give_up(1) and not book.give_up(1)
    assert book.waiting() == [0] and book.ever_unresponsive == {1}
    book.answer(0, True)
    assert book.complete() and book.poll(0.01).unresponsive == []  # not reported twice
    book.open(0.02)
    assert book.answer(1, True) == (True, True) and book.unresponsive == set()


def test_the_gate_keeps_the_simulator_within_the_window():
    gate = ProgressGate(["recorder", "viewer"], window=20, timeout_s=5.0)
    assert gate.missing() == ["recorder", "viewer"]
    gate.report("recorder", 0)
    gate.report("viewer", 5)
    assert gate.missing() == []
    assert gate.allows(gate.ahead_limit(20)) and not gate.allows(gate.ahead_limit(21))
    gate.report("recorder", 3)
    assert gate.allows(gate.ahead_limit(23)) and not gate.allows(gate.ahead_limit(24))
    gate.report("recorder", 2)  # an older report never moves progress back
    assert gate.progress["recorder"] == 3


def test_a_stalled_participant_is_given_up_after_blocking_for_the_timeout():
    gate = ProgressGate(["recorder"], window=20, timeout_s=5.0)
    gate.report("recorder", 10)
    assert gate.poll(100.0, required=10).unresponsive == []  # not blocking: no clock runs
    assert gate.poll(100.0, required=11).unresponsive == []  # blocking from now on
    assert gate.poll(104.9, required=11).unresponsive == []
    assert gate.poll(105.0, required=11).unresponsive == [("recorder", "no progress for 5 s")]
    assert gate.allows(1000)
    assert gate.report("recorder", 10) is False  # a heartbeat without progress does not revive it
    assert gate.allows(1000)
    assert gate.report("recorder", 11) is True
    assert not gate.allows(12)


def test_a_participant_that_left_is_given_up_when_it_blocks():
    gate = ProgressGate(["recorder"], window=1, timeout_s=60.0)
    gate.report("recorder", 4)
    assert gate.poll(0.0, required=4, disconnected=["recorder"]).unresponsive == []
    assert gate.poll(0.0, required=5, disconnected=["recorder"]).unresponsive == [
        ("recorder", "its progress publisher left the graph")]


def test_steps_of_the_first_two_seconds_are_re_sent_quickly_the_others_every_resend_s():
    book = AnswerBook([0, 1], timeout_s=5.0, resend_s=0.5)
    book.open(0.0)
    book.answer(0, True)
    assert book.poll(0.04).resend == [] and book.poll(0.05).resend == [1] and book.poll(0.1).resend == [1]
    book.answer(1, True)
    book.open(1.9)  # still in START_WINDOW_S
    assert book.resend_period_s == 0.05 and book.poll(1.95).resend == [0, 1]
    book.open(2.0)
    assert book.poll(2.45).resend == [] and book.poll(2.5).resend == [0, 1] and book.resend_period_s == 0.5
    held = AnswerBook([0], 5.0, resend_s=0.5)
    held.open(0.0)  # step 0 stays open past the window (an agent being restarted)
    assert [held.poll(t / 100).resend for t in range(195, 201)] == [[0], [], [], [], [], [0]]
    assert held.resend_period_s == 0.5 and held.poll(2.45).resend == [] and held.poll(2.5).resend == [0]
    short = AnswerBook([0], 5.0, resend_s=0.01)
    short.open(0.0)
    assert short.resend_period_s == 0.01  # a shorter resend_s is kept
