"""The ROS-free loop builds its agents without the agent's rclpy node."""
from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.slow  # a fresh interpreter, so that no other test's imports count
def test_importing_plain_loop_does_not_import_rclpy_node():
    probe = ("import sys, hetform_bringup.plain_loop; "
             "print(sorted(m for m in sys.modules if m in ('rclpy.node', 'hetform_agent.node')))")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, check=True)
    assert result.stdout.strip() == "[]"
