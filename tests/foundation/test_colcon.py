"""The four packages build with colcon in a regular workspace against the same Jazzy wheels.

colcon (colcon-core, colcon-ros, colcon-cmake, colcon-python-setup-py) comes from
requirements/test.txt; nothing is installed at test time. The build itself starts with the
session, in the background (``install`` in this folder's conftest.py).
"""
from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from colcon_build import PACKAGES, PREFIX, VENV_BIN

EXECUTABLES = {"hetform_agent": "hetform_agent", "hetform_sim": "hetform_sim", "hetform_bringup": "hetform"}
pytestmark = [pytest.mark.slow, pytest.mark.timeout(1200)]


def _in_install_space(install: Path, command: str) -> subprocess.CompletedProcess:
    """Run ``command`` in bash after sourcing the install space's local_setup.sh."""
    env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}",
               AMENT_PREFIX_PATH=str(PREFIX))
    env.pop("PYTHONPATH", None)
    return subprocess.run(["bash", "-c", f". {install}/local_setup.sh && {command}"], env=env,
                          capture_output=True, text=True, timeout=120)


def test_every_package_is_in_the_install_space(install):
    for package in PACKAGES:
        assert (install / package / "share" / package / "package.xml").is_file()
        assert (install / package / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
    for package, executable in EXECUTABLES.items():
        path = install / package / "lib" / package / executable
        assert path.is_file() and os.access(path, os.X_OK), path


def test_messages_and_packages_import_from_the_install_space(install):
    script = ("import hetform_msgs.msg as m, hetform_agent, hetform_sim, hetform_bringup;"
              "from rclpy.serialization import serialize_message, deserialize_message;"
              "from ament_index_python.packages import get_package_share_directory as share;"
              "print(m.__file__); print(hetform_agent.__file__); print(hetform_sim.__file__);"
              "print(hetform_bringup.__file__); print(share('hetform_msgs'));"
              "print(deserialize_message(serialize_message(m.BodyMotion(id=3, heading=1.5)), m.BodyMotion).heading)")
    result = _in_install_space(install, f"{sys.executable} -c {shlex.quote(script)}")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.split()
    assert lines[-1] == "1.5"
    for line, package in zip(lines, PACKAGES + ("hetform_msgs",)):
        assert line.startswith(str(install / package)), (line, package)


def test_the_cli_runs_from_the_install_space(install):
    result = _in_install_space(install, f"{install}/hetform_bringup/lib/hetform_bringup/hetform --version")
    assert (result.returncode, result.stdout.strip()) == (0, "hetform 0.1.0"), result.stderr
    result = _in_install_space(install, f"{install}/hetform_bringup/lib/hetform_bringup/hetform check quickstart")
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.splitlines()[-1] == "quickstart.yaml: ok"  # the scenario the install space ships
