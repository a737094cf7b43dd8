"""LeRobot plugin entry: lerobot imports this module by its distribution's name and every
``--robot.type``, ``--teleop.type``, ``--policy.type`` and ``--env.type`` of the ORCA project
registers itself here."""

import orca_lerobot.policies.pt.configuration_pt  # noqa: E402,F401  --policy.type=pt
