"""The ``colcon build`` that test_colcon.py checks, started in the background (conftest.py)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("hetform_msgs", "hetform_agent", "hetform_sim", "hetform_bringup")
VENV_BIN = Path(sys.executable).parent
PREFIX = Path(sys.prefix)
BUILD_NICENESS = 19


class ColconBuild:
    """``colcon build`` of the four packages (hetform_msgs with CMake) in a temporary workspace.

    The sources are copied there, so that neither the build nor setuptools' egg-info touch the
    repository.
    """

    def __init__(self) -> None:
        self.workspace = Path(tempfile.mkdtemp(prefix="hetform-colcon-"))
        for package in PACKAGES:
            shutil.copytree(ROOT / package, self.workspace / "src" / package,
                            ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", "build"))
        env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}",
                   AMENT_PREFIX_PATH=str(PREFIX), CMAKE_PREFIX_PATH=str(PREFIX),
                   COLCON_HOME=str(self.workspace / ".colcon"), MAKEFLAGS="-j2")
        self._output = (self.workspace / "colcon.out").open("w+")
        self._process = subprocess.Popen(
            [str(VENV_BIN / "colcon"), "--log-base", "log", "build", "--base-paths", "src", "--build-base", "build",
             "--install-base", "install", "--event-handlers", "console_direct-",
             "--cmake-args", "-DBUILD_TESTING=OFF", f"-DPython3_EXECUTABLE={sys.executable}"],
            cwd=self.workspace, env=env, stdout=self._output, stderr=subprocess.STDOUT, text=True,
            preexec_fn=lambda: os.nice(BUILD_NICENESS))

    def wait(self, timeout_s: float) -> tuple[int, str]:
        """(exit code, output) of the build, once it has ended."""
        code = self._process.wait(timeout_s)
        self._output.seek(0)
        return code, self._output.read()

    def discard(self) -> None:
        """Stop the build if it still runs and remove the workspace."""
        if self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        self._output.close()
        shutil.rmtree(self.workspace, ignore_errors=True)
