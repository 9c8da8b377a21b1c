"""Fast DDS's shared-memory files that killed processes leave behind (docs/faults.md#shared-memory).

Fast DDS's shared-memory transport gives every participant a port in ``/dev/shm``
(``fastrtps_port<N>``, N from the domain and the participant's index) and data segments,
each held by a lock file while its process lives. A process killed with SIGKILL leaves its
files behind unlocked: a *zombie*. A later participant that gets the same port, the same domain
and index in a later run, can then match every topic and still receive nothing: one run in
four reproduced it here after a SIGKILLed graph on the same domain, an agent that never
answered step 0 and was given up as dead. ``hetform run`` therefore removes the zombies before
it starts any node, with Fast DDS's own tool (``fastdds shm clean``, shipped with the Fast DDS
wheel), which deletes only files whose lock no live process holds.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Callable, NamedTuple

CLEAN_TIMEOUT_S = 20.0
"""Longest the tool may take; it only lists /dev/shm and tries a lock per file [s]."""

_CLEANED = re.compile(r"^(\d+) zombie (ports|segments) cleaned$", re.M)


class ShmCleaning(NamedTuple):
    """What one cleaning removed: zombie ports and zombie data segments."""

    ports: int
    segments: int


class ShmCleanError(RuntimeError):
    """The tool is missing, failed or printed something else than its counts."""


def fastdds_tool() -> list[str] | None:
    """The command line of Fast DDS's ``fastdds`` tool: the wheel's script under this Python's
    prefix, else a ``fastdds`` on PATH (a system install); None if there is neither."""
    script = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"
    if script.is_file():
        return [sys.executable, str(script)]
    found = shutil.which("fastdds")
    return None if found is None else [found]


def parse_clean_output(text: str) -> ShmCleaning:
    """The counts in the output of ``fastdds shm clean``.

    :raises ShmCleanError: either count is missing.
    """
    counts = {kind: int(n) for n, kind in _CLEANED.findall(text)}
    if set(counts) != {"ports", "segments"}:
        raise ShmCleanError(f"unexpected output of fastdds shm clean: {text.strip()[:200]!r}")
    return ShmCleaning(counts["ports"], counts["segments"])


def clean_zombie_shm() -> ShmCleaning:
    """Remove every zombie Fast DDS shared-memory file of this machine (``fastdds shm clean``).

    :raises ShmCleanError: no tool, or it failed; the caller says so and goes on.
    """
    tool = fastdds_tool()
    if tool is None:
        raise ShmCleanError("Fast DDS's fastdds tool is not installed")
    try:
        done = subprocess.run([*tool, "shm", "clean"], capture_output=True, text=True, timeout=CLEAN_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise ShmCleanError(f"fastdds shm clean did not run: {err}") from None
    if done.returncode != 0:
        raise ShmCleanError(f"fastdds shm clean exited with {done.returncode}: {done.stderr.strip()[:200]}")
    return parse_clean_output(done.stdout)


def clean_before_run(report: Callable[[str], None]) -> None:
    """What a launcher does before it starts a node: clean, and report what it removed, or why
    it could not (the run goes on: most runs meet no zombie)."""
    try:
        cleaned = clean_zombie_shm()
    except ShmCleanError as err:
        report(f"warning: {err}: a port left by a killed process may leave a node of this run deaf"
               " (docs/faults.md#shared-memory)")
        return
    if cleaned.ports or cleaned.segments:
        report(f"removed {cleaned.ports} shared-memory port(s) and {cleaned.segments} segment(s) that killed"
               " processes left behind (docs/faults.md#shared-memory)")
