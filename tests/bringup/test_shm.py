"""Removing the shared-memory files that killed processes leave (hetform_bringup.shm)."""
from __future__ import annotations

import fcntl
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hetform_bringup.shm import ShmCleanError, ShmCleaning, fastdds_tool, parse_clean_output

SHM = Path("/dev/shm")
# The tool's own output (Fast DDS 2.14), hand-copied.
TOOL_OUTPUT = "shm.clean:\n3 ports in use\n12 segments in use\n7 zombie ports cleaned\n64 zombie segments cleaned\n"


def test_the_counts_are_read_from_the_tools_output():
    assert parse_clean_output(TOOL_OUTPUT) == ShmCleaning(ports=7, segments=64)


@pytest.mark.parametrize("text", ["", "shm.clean:\n7 zombie ports cleaned\n", "Traceback (most recent call last):"])
def test_output_without_both_counts_is_an_error(text):
    with pytest.raises(ShmCleanError, match="unexpected output of fastdds shm clean"):
        parse_clean_output(text)


def test_the_tool_is_the_one_the_fast_dds_wheel_installed():
    assert fastdds_tool() == [sys.executable, str(Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py")]


def _port_files(port: int) -> list[Path]:
    """A Fast DDS port's segment, lock and mutex files, as the transport names them."""
    return [SHM / f"fastrtps_port{port}", SHM / f"fastrtps_port{port}_el", SHM / f"sem.fastrtps_port{port}_mutex"]


@pytest.fixture
def fake_ports():
    """Two ports no run uses (above domain 232's): one a zombie, one whose lock this test holds."""
    zombie, held = (65530 + os.getpid() % 3, 65534)
    for path in _port_files(zombie) + _port_files(held):
        path.write_bytes(b"")
    with open(SHM / f"fastrtps_port{held}_el", "ab") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield zombie, held
    for path in _port_files(zombie) + _port_files(held):
        path.unlink(missing_ok=True)


@pytest.mark.slow
def test_only_an_unlocked_port_is_removed(fake_ports):
    from hetform_bringup.shm import clean_zombie_shm
    zombie, held = fake_ports
    cleaned = clean_zombie_shm()
    assert cleaned.ports >= 1
    assert not any(path.exists() for path in _port_files(zombie))
    assert all(path.exists() for path in _port_files(held))


@pytest.mark.slow
def test_hetform_run_removes_the_zombies_before_it_starts(fake_ports, tmp_path, domain_id):
    zombie, held = fake_ports
    done = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "run", "quickstart", "--duration", "0.2",
                           "--no-record", "--run-dir", str(tmp_path / "run"), "--domain", str(domain_id)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "shared-memory port(s)" in done.stdout.splitlines()[1], done.stdout  # before any node is started
    assert not (SHM / f"fastrtps_port{zombie}").exists() and (SHM / f"fastrtps_port{held}").exists()
