"""`hetform run` as a child process, the processes it starts (from /proc), and what its bag holds."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from rclpy.serialization import deserialize_message

from hetform_bringup.bag_reader import BagReader
from hetform_bringup.processes import stat_fields


def launch(args: list[str], tmp_path: Path, domain_id: int, env: dict[str, str] | None = None) -> subprocess.Popen:
    """`hetform run ARGS` in its own domain, run folder tmp_path/run, output piped (text); ``env`` is added."""
    env = dict(os.environ, **(env or {}), ROS_DOMAIN_ID=str(domain_id))
    return subprocess.Popen([sys.executable, "-m", "hetform_bringup.cli", "run", *args, "--domain", str(domain_id),
                             "--run-dir", str(tmp_path / "run")], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, cwd=tmp_path)


def finish(proc: subprocess.Popen, timeout_s: float) -> str:
    """The output of a launched run once it has ended; killed (never left behind) if it outlives ``timeout_s``."""
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
    return out


def cmdline(pid: int) -> str:
    """The command line of a process, "" once it is gone."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def still_running(pids: list[int]) -> list[str]:
    """Each live process of ``pids`` as "pid state [wchan of each thread]: cmdline", for the message
    of an assertion that they are all gone (a hang in a shutdown shows where it waits)."""
    out = []
    for pid in pids:
        fields = stat_fields(f"/proc/{pid}/stat")
        if fields is None or fields[0] == "Z":
            continue
        try:
            waits = sorted(wchan if (wchan := Path(f"/proc/{pid}/task/{task}/wchan").read_text()) not in ("", "0")
                           else "running" for task in os.listdir(f"/proc/{pid}/task"))
        except OSError:
            waits = []
        out.append(f"{pid} {fields[0]} {waits}: {cmdline(pid)}")
    return out


def niceness(pid: int) -> int | None:
    """The nice value of a process (field 19 of /proc/<pid>/stat), None once it is gone."""
    fields = stat_fields(f"/proc/{pid}/stat")
    return None if fields is None else int(fields[16])


def thread_niceness(pid: int) -> set[int]:
    """The nice values of every thread of a process (Linux keeps one per thread), empty once it is gone."""
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return set()
    fields = (stat_fields(f"/proc/{pid}/task/{task}/stat") for task in tasks)
    return {int(f[16]) for f in fields if f is not None}


def command_stamps(bag: Path, agent_id: int) -> tuple[int, list[int]]:
    """(messages recorded on /agent_<id>/cmd, the distinct stamps they answer, in order) [ns].

    An agent answers a step again when the simulator re-sends it unanswered (every
    ``resend_s`` of wall time, docs/design.md#lockstep), so a slow machine records some
    commands twice: the stamps, not the count, say whether every step was answered.
    """
    from hetform_msgs.msg import ControlInput

    with BagReader(bag) as reader:
        stamps = [deserialize_message(m.data, ControlInput).header.stamp
                  for m in reader.messages([f"/agent_{agent_id}/cmd"])]
    return len(stamps), list(dict.fromkeys(s.sec * 10**9 + s.nanosec for s in stamps))
