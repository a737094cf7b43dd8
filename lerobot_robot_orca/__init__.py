"""LeRobot plugin entry: lerobot imports this module by its distribution's name and every
``--robot.type``, ``--teleop.type``, ``--policy.type`` and ``--env.type`` of the ORCA project
registers itself here."""

import orca_lerobot.envs.configs  # noqa: E402,F401  --env.type=orca_cube
import orca_lerobot.policies.pt.configuration_pt  # noqa: E402,F401  --policy.type=pt
from orca_lerobot.robots.orca_hand import OrcaHand, OrcaHandConfig  # noqa: E402, F401  --robot.type=orca_hand
from orca_lerobot.robots.orca_twin import OrcaTwin, OrcaTwinConfig  # noqa: E402, F401  --robot.type=orca_twin
from orca_lerobot.teleoperators.orca_replay import OrcaReplay, OrcaReplayConfig  # noqa: E402, F401
from orca_lerobot.teleoperators.orca_sweep import OrcaSweep, OrcaSweepConfig  # noqa: E402, F401
