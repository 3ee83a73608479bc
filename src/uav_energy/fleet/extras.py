"""The optional extra ``uav-energy[fleet]``: Dask's distributed engine and pyarrow.

Neither is a dependency of the project: a command that needs them checks with
:func:`require` before any work, and says in one line which extra to install."""

from __future__ import annotations

import importlib

from uav_energy.errors import InputError

EXTRA = "fleet"
INSTALL = f"pip install 'uav-energy[{EXTRA}]'"
PARQUET = ("pyarrow", "pyarrow.parquet")
ENGINE = ("dask", "distributed")


def require(command: str, modules: tuple[str, ...]) -> None:
    """Import ``modules`` (e.g. :data:`PARQUET` + :data:`ENGINE`), or raise the one-line
    :class:`InputError` (exit 2) that names the extra to install."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise InputError(
                f"uav-energy {command} needs the optional extra '{EXTRA}' ({name} cannot be "
                f"imported: {exc})",
                hint=INSTALL,
            ) from None
