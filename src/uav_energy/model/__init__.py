"""The paper's physics, pure numpy/scipy (no I/O, no pymavlink, textual or mcap).

Modules: :mod:`params` (Table I preset, the profile layout), :mod:`motor` (eqs. DCmotor,
current, energy2), :mod:`attitude` (Lemma 2), :mod:`motion` (six-stage legs), :mod:`hover`
(hover and communication), :mod:`dlc` (laser charging), :mod:`kibam` (battery wells),
:mod:`pack` (N packs with roles), :mod:`load` (battery current modes), :mod:`voltage`, :mod:`descent`, :mod:`trajectory`.
The paper's Section V experiment and Figs. 1-5 are :mod:`uav_energy.paper`, above this
package; TOML profile files are :mod:`uav_energy.profile_file`.
"""

from uav_energy.model.kibam import CurrentSegment, KibamState
from uav_energy.model.motor import MotorCoefficients, Variant, coefficients
from uav_energy.model.params import PHANTOM2_E300, VehicleParams

__all__ = [
    "PHANTOM2_E300",
    "CurrentSegment",
    "KibamState",
    "MotorCoefficients",
    "Variant",
    "VehicleParams",
    "coefficients",
]
