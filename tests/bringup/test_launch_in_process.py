"""The in-process launcher's environment for its DDS participant (no node spun)."""
from __future__ import annotations

import os

import pytest

from hetform_bringup.launch_in_process import ASYNCHRONOUS_PUBLICATION, PUBLICATION_MODE_VARIABLE, publication_mode


def test_the_mode_holds_within_the_block_and_is_gone_after(monkeypatch):
    monkeypatch.delenv(PUBLICATION_MODE_VARIABLE, raising=False)
    with publication_mode(ASYNCHRONOUS_PUBLICATION):
        assert os.environ[PUBLICATION_MODE_VARIABLE] == "ASYNCHRONOUS"
    assert PUBLICATION_MODE_VARIABLE not in os.environ


def test_a_mode_set_by_the_user_is_kept(monkeypatch):
    monkeypatch.setenv(PUBLICATION_MODE_VARIABLE, "SYNCHRONOUS")
    with publication_mode(ASYNCHRONOUS_PUBLICATION):
        assert os.environ[PUBLICATION_MODE_VARIABLE] == "SYNCHRONOUS"
    assert os.environ[PUBLICATION_MODE_VARIABLE] == "SYNCHRONOUS"


def test_no_mode_changes_nothing_and_an_error_in_the_block_still_restores(monkeypatch):
    monkeypatch.delenv(PUBLICATION_MODE_VARIABLE, raising=False)
    with publication_mode(None):
        assert PUBLICATION_MODE_VARIABLE not in os.environ
    with pytest.raises(RuntimeError), publication_mode(ASYNCHRONOUS_PUBLICATION):
        raise RuntimeError("a node that fails to build")
    assert PUBLICATION_MODE_VARIABLE not in os.environ
