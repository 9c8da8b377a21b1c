"""Shared fixtures: every test that touches ROS gets its own Context and DDS domain."""
from __future__ import annotations

import os
import sys

import pytest

os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# Any other RMW makes `import rclpy` exit the whole pytest process with code 102.
if os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp":
    del os.environ["RMW_IMPLEMENTATION"]


@pytest.fixture
def domain_id():
    """A DDS domain id of this test's own."""
    from hetform_bringup.testing import unique_domain_id
    return unique_domain_id()


@pytest.fixture
def ros_context(domain_id):
    """A fresh rclpy Context on the test's own domain, always shut down."""
    from hetform_bringup.testing import isolated_context
    with isolated_context(domain_id) as context:
        yield context


@pytest.fixture
def executor(ros_context):
    """A background single-threaded executor on the test's context."""
    from hetform_bringup.testing import BackgroundExecutor
    background = BackgroundExecutor(ros_context)
    yield background
    background.shutdown()
