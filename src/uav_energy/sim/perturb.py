"""A vehicle that is not its datasheet: seeded draws of the parameters around a profile.

The monitor is given the nominal profile (Table I, or the user's); the simulator can fly a
vehicle whose parameters each lie somewhere within +-``fraction`` of it, as a real vehicle's
do (a heavier payload, a worn bearing, an aged pack), so that the monitor's accuracy on a
simulated flight is measured on a vehicle it does not know exactly.

Drawn, each uniformly within +-fraction of the base value, from
``numpy.random.default_rng(seed)`` in the order of :data:`DRAWN`:

- airframe: the mass m and the drag area C_d A;
- motor: the friction torque T_f, the viscous damping D_f, the drag torque coefficient
  kappa_0, the rotor inertia J and the winding resistance R;
- battery: the capacity B, the splitting factor omega (clipped into [0.05, 0.95]: the KiBaM
  needs 0 < omega < 1) and the rate constant k.

Kept as they are:

- the motor constants kappa_T and kappa_E: they set the rpm -> current scale, and the
  monitor's regression of the model against the measured current needs a fixed reference;
- the thrust (lift) coefficient rho: the flight depends on it only through rho/m (the
  thrust per mass the six-stage law and the hover speed v_h = sqrt(m g / 4 rho) see, the
  wind being a force), and m is drawn: drawing both would only widen the spread of one
  ratio, not add a way the vehicle can differ;
- the maximum rotor speed, the inertias and arm length of the airframe (the attitude law),
  the nominal voltage, the maximum charge current and the internal resistance of the pack,
  the DLC and communication parameters (the equipment's ratings, not its wear).

``fraction = 0`` returns the base itself.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from uav_energy.errors import ParameterError
from uav_energy.model.params import VehicleParams

MAX_FRACTION = 0.5
"""The widest draw the simulator offers (``sim --perturb``): +-50% of every drawn value."""

DRAWN: tuple[tuple[str, str], ...] = (
    ("airframe", "mass_kg"),
    ("airframe", "drag_area_m2"),
    ("motor", "friction_torque_n_m"),
    ("motor", "viscous_damping_n_m_s_rad"),
    ("motor", "drag_coefficient_n_m_s2_rad2"),
    ("motor", "rotor_inertia_kg_m2"),
    ("motor", "resistance_ohm"),
    ("battery", "capacity_as"),
    ("battery", "splitting_factor"),
    ("battery", "rate_constant_per_s"),
)
"""(group, field) of every drawn parameter, in the order of the draws."""

SPLITTING_FACTOR_RANGE = (0.05, 0.95)


def perturbed_vehicle(base: VehicleParams, fraction: float, seed: int) -> VehicleParams:
    """``base`` with each parameter of :data:`DRAWN` drawn uniformly within +-``fraction``
    of its value (seeded: the same seed gives the same vehicle); ``base`` itself for 0.

    The drawn vehicle is named after the base, the fraction and the seed. Raises
    :class:`ParameterError` for a fraction outside [0, MAX_FRACTION].
    """
    if not (math.isfinite(fraction) and 0.0 <= fraction <= MAX_FRACTION):
        raise ParameterError(
            "perturb", f"must be a fraction from 0 to {MAX_FRACTION:g}, got {fraction!r}"
        )
    if fraction == 0.0:
        return base
    factors = 1.0 + np.random.default_rng(seed).uniform(-fraction, fraction, len(DRAWN))
    changes: dict[str, dict[str, float]] = {}
    for (group, name), factor in zip(DRAWN, factors, strict=True):
        value = getattr(getattr(base, group), name) * float(factor)
        if (group, name) == ("battery", "splitting_factor"):
            value = min(max(value, SPLITTING_FACTOR_RANGE[0]), SPLITTING_FACTOR_RANGE[1])
        changes.setdefault(group, {})[name] = value
    groups = {group: replace(getattr(base, group), **values) for group, values in changes.items()}
    return replace(base, name=f"{base.name}-perturbed-{fraction:g}-seed{seed}", **groups)
