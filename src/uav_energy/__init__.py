"""uav-energy: onboard energy monitor and co-simulator for quadrotor UAVs.

The physics (Jaafar & Yanikomeroglu's energy model and the Kinetic Battery Model)
lives in :mod:`uav_energy.model`, which is pure numpy/scipy.
"""

__version__ = "0.1.0"
