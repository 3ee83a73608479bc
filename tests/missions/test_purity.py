"""Missions are pure data: no pymavlink, and the constants agree with MAVLink's common.xml."""

import subprocess
import sys

from uav_energy.missions import items


def test_importing_missions_leaves_pymavlink_out():
    code = (
        "import sys, pkgutil, importlib, uav_energy.missions as m\n"
        "for mod in pkgutil.iter_modules(m.__path__):\n"
        "    importlib.import_module(f'uav_energy.missions.{mod.name}')\n"
        "m.load_mission('survey').to_items()\n"
        "bad = [n for n in sys.modules if n.split('.')[0] in ('pymavlink', 'textual', 'mcap')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_constants_match_pymavlink_common():
    from pymavlink.dialects.v20 import common

    for name in dir(items):
        if name.startswith(("MAV_CMD_", "MAV_FRAME_", "MAV_MISSION_TYPE_")):
            assert getattr(items, name) == getattr(common, name), name
