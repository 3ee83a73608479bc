"""The paper's physics, pure numpy/scipy (no I/O, no pymavlink, textual or mcap).

Modules: :mod:`params` (Table I preset, TOML profiles), :mod:`motor` (eqs. DCmotor,
current, energy2), :mod:`attitude` (Lemma 2), :mod:`motion` (six-stage legs), :mod:`hover`
(hover and communication), :mod:`dlc` (laser charging), :mod:`kibam` (battery wells),
:mod:`pack` (N packs with roles), :mod:`load` (battery current modes), :mod:`paper`
(Section V), :mod:`sweeps` and :mod:`claims` (Figs. 1-5).
"""

from uav_energy.model.kibam import CurrentSegment, KibamState
from uav_energy.model.motor import MotorCoefficients, Variant, coefficients
from uav_energy.model.params import PHANTOM2_E300, VehicleParams, load_profile

__all__ = [
    "PHANTOM2_E300",
    "CurrentSegment",
    "KibamState",
    "MotorCoefficients",
    "Variant",
    "VehicleParams",
    "coefficients",
    "load_profile",
]
