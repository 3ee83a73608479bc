"""The paper's numerical experiment, above the physics: Section V (:mod:`experiment`), the
sweeps of Figs. 1-5 (:mod:`sweeps`), the paper's stated claims checked against them
(:mod:`claims`), the figures as PNG (:mod:`figures`) and the ``uav-energy paper`` report
(:mod:`report`). :mod:`uav_energy.model` holds the equations these call; nothing in
``model`` imports this package."""
