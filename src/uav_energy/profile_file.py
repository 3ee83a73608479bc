"""Vehicle profiles as TOML files: read (every value overrides a base profile) and
written back exactly. The layout and its checks are :mod:`uav_energy.model.params`'
(:func:`~uav_energy.model.params.with_overrides`); this module is the file edge."""

from __future__ import annotations

import tomllib
from pathlib import Path

from uav_energy.errors import ParameterError
from uav_energy.model.params import (
    PHANTOM2_E300,
    VehicleParams,
    to_profile_dict,
    with_overrides,
)


def load_profile(path: str | Path, base: VehicleParams = PHANTOM2_E300) -> VehicleParams:
    """Read a TOML vehicle profile; every value overrides ``base``.

    Errors name the file and the key: ``parameter 'battery.splitting_factor' in
    profile.toml: must be in (0, 1) exclusive, got 1.2``.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ParameterError(
            "profile", f"cannot read file: {err.strerror}", source=str(p)
        ) from None
    except UnicodeDecodeError as err:
        raise ParameterError(
            "profile", f"not a text file (byte {err.start} is not UTF-8)", source=str(p)
        ) from None
    return loads_profile(text, source=str(p), base=base)


def loads_profile(text: str, *, source: str, base: VehicleParams = PHANTOM2_E300) -> VehicleParams:
    """:func:`load_profile` of a TOML text; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError("profile", f"not valid TOML: {err}", source=source) from None
    except RecursionError:  # tomllib recurses once per level: thousands of [[[[ ...
        raise ParameterError(
            "profile",
            "not a profile: its TOML is nested too deeply to read (a profile is two levels deep)",
            source=source,
        ) from None
    try:
        return with_overrides(base, data)
    except ParameterError as err:
        raise err.in_source(source) from None


def dumps_profile(params: VehicleParams) -> str:
    """A TOML text that :func:`load_profile` reads back to ``params`` exactly."""
    d = to_profile_dict(params)
    lines = [f'name = "{d["name"]}"', f"pack_count = {d['pack_count']}"]
    for group, values in d.items():
        if not isinstance(values, dict):
            continue  # name, pack_count: above
        lines.append("")
        lines.append(f"[{group}]")
        for key, value in values.items():
            lines.append(f"{key} = {value!r}")
    return "\n".join(lines) + "\n"
