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


ROS_FIXTURES = frozenset({"ros_context", "executor", "private_context", "private_executor"})
"""Fixtures that initialise rclpy: a test using one is ``slow`` without saying so itself."""


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects
def pytest_collection_modifyitems(items):
    for item in items:
        if ROS_FIXTURES.intersection(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session", autouse=True)
def _no_zombie_shared_memory(request):
    """Before the tests that use DDS, remove the shared-memory ports that killed processes left:
    one can leave a node of a later test deaf (docs/faults.md#shared-memory). Every ``hetform
    run`` does it again; this covers the tests that start nodes themselves."""
    if "not slow" in (request.config.getoption("markexpr") or ""):
        return
    from hetform_bringup.shm import ShmCleanError, clean_zombie_shm
    try:
        clean_zombie_shm()
    except ShmCleanError as err:
        pytest.fail(f"cannot clean Fast DDS's shared memory: {err}", pytrace=False)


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


@pytest.fixture(autouse=True)
def _unit_tests_touch_no_ros(request, monkeypatch):
    """Under ``-m "not slow"`` (``make test-fast``), a test that initialises rclpy or starts a
    process fails unless it carries the ``slow`` marker, so the fast set stays unit tests."""
    if "not slow" not in (request.config.getoption("markexpr") or "") or request.node.get_closest_marker("slow"):
        return
    import subprocess

    import rclpy

    def refuse(what):
        def call(*_args, **_kwargs):
            pytest.fail(f"{request.node.nodeid} {what} but is not marked slow (pytest.ini)", pytrace=False)
        return call
    monkeypatch.setattr(rclpy, "init", refuse("initialises rclpy"))
    monkeypatch.setattr(subprocess, "Popen", refuse("starts a process"))
