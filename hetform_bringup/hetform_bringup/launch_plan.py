"""What a run needs before any node starts: the scenario with the command line's overrides,
the run folder and every node's ``ros__parameters`` file (:func:`plan_run`).

A run is a folder (``runs/<scenario>-<time>/``) holding the scenario, the generated
``ros__parameters`` file of every node, each process's log and the bag.
"""
from __future__ import annotations

import dataclasses
import itertools
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from .bag_layout import RUN_BAG_FOLDER, RUN_SCENARIO_FILE
from .check import load_checked
from .params import write_parameter_files
from .scenario import Scenario, resolve


RUNS_DIR = Path("runs")
LAUNCHER_PARTICIPANT = "launcher"
"""The launcher's ground-truth watch is a lockstep participant: its summary misses no step."""


class LaunchError(Exception):
    """A run that cannot start or ends badly; the message is one line."""


@dataclass
class RunPlan:
    """What a run needs before any node starts."""

    scenario: Scenario
    scenario_path: Path
    run_dir: Path
    param_files: dict[str, Path]
    bag: Path | None
    topics: list[tuple[str, str]]
    domain_id: int


def apply_overrides(scenario: Scenario, *, duration_s: float | None = None, realtime: bool = False,
                    record: bool | None = None, controller_preset: str | None = None) -> Scenario:
    """The scenario with the command line's overrides (duration, mode, recording, preset) applied.

    ``controller_preset`` replaces the preset of every controller; options the scenario sets
    explicitly over its preset stay.
    """
    if controller_preset is not None:
        from hetform_agent.controller import CONTROLLER_PRESETS
        if controller_preset not in CONTROLLER_PRESETS:
            raise LaunchError(f"--controller-preset must be one of {', '.join(CONTROLLER_PRESETS)}, "
                              f"got {controller_preset!r}")
        agents = tuple(dataclasses.replace(a, controller=dataclasses.replace(a.controller, preset=controller_preset))
                       for a in scenario.agents)
        leader = scenario.leader
        if leader.controller is not None:
            leader = dataclasses.replace(leader, controller=dataclasses.replace(leader.controller,
                                                                               preset=controller_preset))
        scenario = dataclasses.replace(scenario, agents=agents, leader=leader)
    timing = scenario.timing
    if duration_s is not None:
        if not duration_s > 0:
            raise LaunchError(f"--duration must be positive, got {duration_s:g}")
        timing = dataclasses.replace(timing, duration_s=float(duration_s))
    if realtime:
        timing = dataclasses.replace(timing, mode="realtime")
    recording = scenario.record if record is None else dataclasses.replace(scenario.record, enabled=record)
    return dataclasses.replace(scenario, timing=timing, record=recording)


def new_run_dir(name: str, runs_dir: Path = RUNS_DIR) -> Path:
    """Create and return ``runs_dir/<name>-<date>-<time>``, with ``-2``, ``-3``, ... when runs
    started in the same second (a sweep's runs side by side) took that name. Each candidate is
    claimed by its creation, so two launchers never share one."""
    stem = runs_dir / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    runs_dir.mkdir(parents=True, exist_ok=True)
    for n in itertools.count(1):
        candidate = stem if n == 1 else stem.with_name(f"{stem.name}-{n}")
        try:
            candidate.mkdir()
        except FileExistsError:
            continue
        return candidate
    raise AssertionError("unreachable")


def plan_run(scenario_arg: str, *, run_dir: Path | None = None, bag: Path | None = None,
             record: bool | None = None, topics: Sequence[str] = (), duration_s: float | None = None,
             realtime: bool = False, domain_id: int | None = None, controller_preset: str | None = None) -> RunPlan:
    """Validate the scenario, create the run folder and write every node's parameter file.

    :raises ScenarioError: the scenario has errors (each a line).
    :raises LaunchError: bad command-line values.
    """
    from .recorder import RecorderError, scenario_topics, select_topics

    path = resolve(scenario_arg)
    scenario = load_checked(path)
    want_record = record if record is not None else (True if bag is not None else None)
    scenario = apply_overrides(scenario, duration_s=duration_s, realtime=realtime, record=want_record,
                               controller_preset=controller_preset)
    if run_dir is None:
        run_dir = new_run_dir(scenario.name)
    else:
        run_dir = Path(run_dir)
        if run_dir.exists() and any(run_dir.iterdir()):
            raise LaunchError(f"run folder {run_dir} exists and is not empty")
        run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "logs").mkdir(exist_ok=True)
    shutil.copyfile(path, run_dir / RUN_SCENARIO_FILE)
    participants = [LAUNCHER_PARTICIPANT] + (["recorder"] if scenario.record.enabled else [])
    param_files = write_parameter_files(scenario, run_dir, participants)
    try:
        selected = select_topics(scenario_topics(scenario), topics) if topics else scenario_topics(scenario)
    except RecorderError as err:
        raise LaunchError(str(err)) from None
    if scenario.record.enabled and bag is None:
        bag = run_dir / RUN_BAG_FOLDER
    if domain_id is None:
        domain_id = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    if not 0 <= domain_id <= 232:
        raise LaunchError(f"--domain must be 0..232, got {domain_id}")
    return RunPlan(scenario, path, run_dir, param_files, bag if scenario.record.enabled else None, selected,
                   domain_id)
