"""The launcher's child processes: log capture, ordered stop; a process lowering its own priority."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from hetform_bringup.processes import ProcessGroup, descendants, split_stat, stat_fields

pytestmark = pytest.mark.slow  # starts processes


def _run(group: ProcessGroup, name: str, code: str, tmp_path) -> str:
    child = group.start(name, [sys.executable, "-c", code], tmp_path / f"{name}.log")
    child.process.wait(timeout=30)
    child.close_log()
    return (tmp_path / f"{name}.log").read_text().strip()


def _started(group: ProcessGroup, name: str, code: str, tmp_path):
    """Start ``code`` as child ``name`` and wait until it has printed ``up`` (its set-up is done)."""
    child = group.start(name, [sys.executable, "-c", code], tmp_path / f"{name}.log")
    deadline = time.monotonic() + 30.0
    while "up" not in (tmp_path / f"{name}.log").read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    return child


_THREAD_NICENESS = """\
import os, threading
from hetform_bringup.processes import lower_priority, stat_fields
def nice_values():
    return sorted(int(stat_fields(f"/proc/self/task/{t}/stat")[16]) for t in os.listdir("/proc/self/task"))
started, done = threading.Event(), threading.Event()
threading.Thread(target=lambda: (started.set(), done.wait())).start()
started.wait()
print(nice_values())
os.nice(3)
print(nice_values())
lower_priority(4)
print(nice_values())
done.set()
"""


def test_lower_priority_lowers_every_thread_where_os_nice_lowers_only_its_caller(tmp_path):
    out = _run(ProcessGroup(dict(os.environ)), "threads", _THREAD_NICENESS, tmp_path).splitlines()
    base = os.nice(0)
    assert out == [str([base, base]), str(sorted([base, min(19, base + 3)])),
                   str(sorted([min(19, base + 4), min(19, base + 7)]))], out


def test_stop_all_stops_a_running_child_with_sigint(tmp_path):
    group = ProcessGroup({})
    code = ("import signal, sys, time\n"
            "signal.signal(signal.SIGINT, lambda *_: (print('got SIGINT', flush=True), sys.exit(0)))\n"
            "print('up', flush=True)\n"
            "time.sleep(60)\n")
    child = _started(group, "sleeper", code, tmp_path)  # its SIGINT handler is installed
    group.stop_all(grace_s=10.0)
    assert child.poll() == 0
    assert "got SIGINT" in (tmp_path / "sleeper.log").read_text()
    assert group.alive_pids() == []


def test_a_child_that_ignores_sigint_gets_sigterm_after_the_grace_and_is_reported(tmp_path):
    group = ProcessGroup({})
    code = ("import signal, time\n"
            "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
            "print('up', flush=True)\n"
            "time.sleep(60)\n")
    stubborn = _started(group, "agent_2", code, tmp_path)
    # Its own SIGINT handler: a suite started in the background (`.ci/run &`) passes SIGINT on ignored.
    polite_code = ("import signal, time\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
                   "print('up', flush=True)\ntime.sleep(60)\n")
    polite = _started(group, "agent_1", polite_code, tmp_path)
    lines: list[str] = []
    started = time.monotonic()
    assert group.stop(["agent_1", "agent_2"], grace_s=3.0, report=lines.append) == [("agent_2", "SIGTERM")]
    assert time.monotonic() - started < 3.0 + 3.0  # the grace, then SIGTERM ends it at once
    assert (polite.poll(), stubborn.poll()) == (-signal.SIGINT, -signal.SIGTERM)
    assert lines == ["warning: agent_2 did not stop within 3 s of SIGINT: sent it SIGTERM"]


def test_an_unexpected_exit_is_reported_once(tmp_path):
    group = ProcessGroup({})
    child = group.start("crasher", [sys.executable, "-c", "raise SystemExit(3)"], tmp_path / "crasher.log")
    child.process.wait(timeout=30)
    assert [(c.name, code) for c, code in group.unexpected_exits()] == [("crasher", 3)]
    assert group.unexpected_exits() == []


def test_dump_silent_aborts_only_a_silent_child_with_its_stack_in_the_log(tmp_path):
    group = ProcessGroup({"PYTHONFAULTHANDLER": "1"})
    stuck = group.start("stuck", [sys.executable, "-c", "import time\ndef waiting_forever():\n    time.sleep(60)\n"
                                  "waiting_forever()\n"], tmp_path / "stuck.log")
    talker = group.start("talker", [sys.executable, "-u", "-c", "import time; print('up'); time.sleep(60)"],
                         tmp_path / "talker.log")
    deadline = time.monotonic() + 30.0
    while "up" not in (tmp_path / "talker.log").read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)  # the stuck one is in its sleep by now
    try:
        assert group.dump_silent(["stuck", "talker", "absent"], min_age_s=60.0) == []  # may still be importing
        assert group.dump_silent(["stuck", "talker", "absent"], min_age_s=0.5) == [stuck]
        assert stuck.poll() == -signal.SIGABRT and talker.poll() is None
        log = (tmp_path / "stuck.log").read_text()
        assert "Fatal Python error: Aborted" in log and "in waiting_forever" in log, log
        assert group.unexpected_exits() == []  # aborted on purpose
    finally:
        group.stop_all(grace_s=5.0)
    assert not list(tmp_path.glob("core*"))


def test_restart_aborts_the_child_with_its_stacks_and_starts_it_again_on_the_same_log(tmp_path):
    group = ProcessGroup({"PYTHONFAULTHANDLER": "1", "PATH": os.environ["PATH"]})
    script = ("import sys, time\nprint('up', flush=True)\ndef deaf():\n    time.sleep(60)\ndeaf()\n")
    first = group.start("agent_1", [sys.executable, "-c", script], tmp_path / "agent_1.log")
    log = tmp_path / "agent_1.log"
    try:
        deadline = time.monotonic() + 30.0
        while "up" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)  # in its sleep by now
        second = group.restart("agent_1")
        assert first.poll() == -signal.SIGABRT and second.poll() is None and group.children["agent_1"] is second
        assert second.argv == first.argv and second.pid != first.pid
        while log.read_text().count("up") < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        text = log.read_text()
        assert text.index("in deaf") < text.rindex("up"), text  # the old stacks, then the new process
        assert group.unexpected_exits() == []  # restarted on purpose
    finally:
        group.stop_all(grace_s=5.0)
    assert not list(tmp_path.glob("core*"))


def test_descendants_are_children_and_grandchildren_but_not_the_root():
    spawner = ("import subprocess, sys; c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)']);"
               " print(c.pid, flush=True); c.wait()")
    child = subprocess.Popen([sys.executable, "-c", spawner], stdout=subprocess.PIPE, text=True)
    grandchild = None
    try:
        grandchild = int(child.stdout.readline())
        assert descendants(child.pid) == [grandchild]
        assert {child.pid, grandchild} <= set(descendants(os.getpid()))
    finally:
        if grandchild is not None:
            os.kill(grandchild, signal.SIGTERM)
        child.wait(timeout=30)
        child.stdout.close()


def test_split_stat_takes_the_fields_after_the_last_parenthesis():
    # A command name may hold spaces and parentheses (proc(5)); the fields start after the last ")".
    name, fields = split_stat("4242 (a) b (c)) S 1 4242 4242 0 -1\n")
    assert name == "a) b (c)"
    assert fields == ["S", "1", "4242", "4242", "0", "-1"]


def test_stat_fields_of_this_process_and_of_none():
    fields = stat_fields(f"/proc/{os.getpid()}/stat")
    assert fields[0] == "R" and int(fields[1]) == os.getppid()
    assert stat_fields("/proc/0/stat") is None
