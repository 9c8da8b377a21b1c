"""The ``hetform`` command line.

One subparser per command, each registered by an ``_add_<command>`` function in
:data:`COMMANDS` that sets ``handler``: a function ``(args) -> exit code``. A new command is one
more register function and handler. User errors are one line each and exit code 1, never a
traceback: handlers raise :class:`CliError` (or let a ``ScenarioError`` through) for them.
"""
from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

import yaml

from hetform_agent.common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

from . import __version__
from .check import check_file
from .generate import add_generate_arguments
from .launcher import add_node_arguments, add_run_arguments
from .plot import add_plot_arguments
from .replay import add_replay_arguments
from .report import add_report_arguments
from .scenario import ScenarioError, resolve, shipped_scenarios

Handler = Callable[[argparse.Namespace], int]


class CliError(Exception):
    """A user error with a one-line message (the command exits 1)."""


def _check(args: argparse.Namespace) -> int:
    """``hetform check SCENARIO...``: every problem on one line, then a summary per file."""
    failed = False
    for name in args.scenario:
        try:
            path = resolve(name)
        except ScenarioError as err:
            print("\n".join(err.lines()))
            failed = True
            continue
        report = check_file(path)
        for line in report.lines():
            print(line)
        print(report.summary())
        failed = failed or bool(report.errors)
    return 1 if failed else 0


def _add_check(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "check", help="validate scenario files against the schema and the paper's conditions",
        description="Check scenarios: schema and types, ids, Assumption 2 (graph), weights,"
                    " Assumption 1 (vehicles), Theorem 1 gain conditions, the sampled boundary"
                    " layer. Exit code 1 if any file has an error.")
    parser.add_argument("scenario", nargs="+", help="a scenario file, or the name of a shipped scenario")
    parser.set_defaults(handler=_check)


def _list(args: argparse.Namespace) -> int:
    """``hetform list``: the shipped scenarios with their descriptions."""
    shipped = shipped_scenarios()
    width = max((len(name) for name in shipped), default=0)
    for name, path in shipped.items():
        try:
            document = yaml.safe_load(path.read_text(encoding="utf-8"))
            description = " ".join(str(document.get("description", "")).split())
        except (OSError, yaml.YAMLError, AttributeError):
            description = "(unreadable)"
        print(f"{name:<{width}}  {description}" if args.verbose else name)
    return EXIT_OK


def _add_list(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser("list", help="list the shipped scenarios",
                                 description="List the scenarios shipped with hetform_bringup.")
    parser.add_argument("-q", "--quiet", dest="verbose", action="store_false",
                        help="names only, without descriptions")
    parser.set_defaults(handler=_list)


COMMANDS: tuple[Callable[[argparse._SubParsersAction], object], ...] = (
    _add_check, _add_list, add_run_arguments, add_node_arguments, add_replay_arguments, add_plot_arguments,
    add_report_arguments, add_generate_arguments)
"""Register functions, one per command, in help order."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="hetform", description="Time-varying formation control of heterogeneous planar"
                                    " underactuated vehicles (ROS 2).")
    parser.add_argument("--version", action="version", version=f"hetform {__version__}")
    commands = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    commands.required = True
    for register in COMMANDS:
        register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hetform`` console script.

    :param argv: arguments without the program name (default: ``sys.argv[1:]``).
    :returns: the exit code: 0 on success, 1 on a user error (2 for bad command-line usage).
    """
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ScenarioError as err:
        print("\n".join(err.lines()), file=sys.stderr)
    except CliError as err:
        print(f"hetform {args.command}: {err}", file=sys.stderr)
    except KeyboardInterrupt:
        print(f"hetform {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
