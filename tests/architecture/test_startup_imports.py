"""A command's process imports what the command needs (issue 21: startup is part of every
replay's time). Run as real processes: ``uav-energy replay LOG --headless --export P`` and
``uav-energy replay --help``, each reporting ``sorted(sys.modules)`` at exit through a small
wrapper."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "replay_logs" / "paper_experiment.mcap"

# runs the CLI as `python -m uav_energy` does, and writes the modules loaded at exit
WRAPPER = """
import atexit, json, runpy, sys
out = sys.argv[1]
atexit.register(lambda: open(out, "w").write(json.dumps(sorted(sys.modules))))
sys.argv = ["uav-energy", *sys.argv[2:]]
runpy.run_module("uav_energy", run_name="__main__")
"""

# What a headless replay of an MCAP log must not load, and why it would be there:
NOT_IMPORTED = {
    "textual": "the dashboard (a headless run has none)",
    "matplotlib": "figures (plan --plot, calibrate, paper --figures)",
    # scipy: none. The flight-time roots fall back on model.roots.brentq_floats (scipy's
    # brentq step for step, tested equal bit for bit), and scipy.integrate is only the
    # KiBaM's ODE cross-check: importing scipy took ~0.5-1 s of every process
    "scipy": "no part of a replay uses it",
    "pymavlink.mavutil": "the live link's connection (mavutil imports every dialect)",
    "pymavlink.DFReader": "the DataFlash (.bin) importer",
    "orangebox": "the Betaflight importer",
}


def _modules(tmp_path: Path, *args: str) -> list[str]:
    out = tmp_path / "modules.json"
    done = subprocess.run(
        [sys.executable, "-c", WRAPPER, str(out), *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(out.read_text())


def _loaded(modules: list[str], name: str) -> bool:
    return any(m == name or m.startswith(name + ".") for m in modules)


@pytest.fixture(scope="module")
def headless_replay_modules(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    tmp = tmp_path_factory.mktemp("startup")
    export = tmp / "export.mcap"
    modules = _modules(tmp, "replay", str(LOG), "--headless", "--export", str(export))
    assert export.is_file()  # the replay did its work
    return modules


@pytest.mark.parametrize("name", sorted(NOT_IMPORTED))
def test_a_headless_replay_with_export_does_not_import(headless_replay_modules, name):
    assert not _loaded(headless_replay_modules, name), f"{name}: {NOT_IMPORTED[name]}"


def test_the_wrapper_sees_what_a_replay_does_import(headless_replay_modules):
    """The list is the replay's own: the reader, decoder, monitor and exporter are in it."""
    for name in (
        "mcap",
        "pymavlink.dialects.v20.ardupilotmega",
        "uav_energy.estimator.monitor",
        "uav_energy.sinks.export",
    ):
        assert _loaded(headless_replay_modules, name), name


def test_replay_help_imports_no_scipy_textual_or_matplotlib(tmp_path):
    modules = _modules(tmp_path, "replay", "--help")
    for name in ("scipy", "textual", "matplotlib", "pymavlink.mavutil"):
        assert not _loaded(modules, name), name
