"""Starting `hetform run` from a bench (its processes: ``hetform_bringup.processes.descendants``)."""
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
