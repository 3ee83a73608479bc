"""Every test runs in a folder of its own: a command that writes a default output (a
validation figure "here", an export named by a random argument) writes it there, never into
the clone."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _run_in_a_folder_of_its_own(tmp_path_factory, monkeypatch):
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))
