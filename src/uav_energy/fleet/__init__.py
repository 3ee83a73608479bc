"""A fleet's logs: one row per flight (``batch``, the row contract in
:mod:`uav_energy.fleet.schema`), each pack's health, and the trends (``fleet``). Needs the
optional extra ``uav-energy[fleet]`` (Dask, pyarrow), imported only when a command runs."""
