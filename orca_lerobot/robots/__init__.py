"""LeRobot robots of the ORCA project: ``orca_hand`` (the real hand, through orca-core) and
``orca_twin`` (the same features, backed by the MuJoCo task).  ``features`` is their shared
contract with the dataset schema."""
