"""Starting `hetform run` from a bench, and finding the processes it started."""
from __future__ import annotations

import sys
from pathlib import Path


def run_argv(scenario: str | Path, run_dir: str | Path, domain: int, *, duration: float | None = None,
             in_process: bool = False, record: bool = False, realtime: bool = False) -> list[str]:
    """The command line of one `hetform run` (recording off unless ``record``)."""
    argv = [sys.executable, "-m", "hetform_bringup.cli", "run", str(scenario), "--run-dir", str(run_dir),
            "--domain", str(domain)]
    argv += ["--in-process"] if in_process else []
    argv += [] if record else ["--no-record"]
    argv += ["--realtime"] if realtime else []
    argv += [] if duration is None else ["--duration", str(duration)]
    return argv


def descendants(root: int) -> list[int]:
    """Every process below ``root`` (from /proc's parent pids)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out += children.get(pid, [])
        todo += children.get(pid, [])
    return out
