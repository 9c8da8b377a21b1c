"""test_colcon.py's build starts with the session, in the background at nice 19.

Its minute of compiling then runs on the CPU that the other tests leave idle (most of them wait
on discovery, a wall clock or a child process), and the fixture ``install`` waits for it. At
nice 19 it gets about 1.5 % of a core that a nice-0 test wants. It starts only when a test of
test_colcon.py is selected, so ``make test-fast`` never builds.
"""
from __future__ import annotations

from pathlib import Path

import pytest
from colcon_build import PACKAGES, ColconBuild

_BUILD = pytest.StashKey[ColconBuild]()


def pytest_collection_finish(session: pytest.Session) -> None:
    if any(item.path.name == "test_colcon.py" for item in session.items):
        session.config.stash[_BUILD] = ColconBuild()


def pytest_unconfigure(config: pytest.Config) -> None:
    build = config.stash.get(_BUILD, None)
    if build is not None:
        build.discard()


@pytest.fixture(scope="module")
def install(request) -> Path:
    """The install space of the session's ``colcon build``, once it has finished."""
    build = request.config.stash[_BUILD]
    code, output = build.wait(1200)
    assert code == 0, output[-6000:]
    finished = [line.split()[2] for line in output.splitlines() if line.startswith("Finished <<< ")]
    assert finished == list(PACKAGES)
    return build.workspace / "install"
