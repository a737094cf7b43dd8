"""LeRobot teleoperators of the ORCA project: scripted sweeps (``orca_sweep``) and dataset replay
(``orca_replay``), both producing the robots' 17 ``<joint>.pos`` targets in radians."""
