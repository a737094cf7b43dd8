# ROS 2 MCAP bags of the real hand -> LeRobot dataset (orca-lerobot ingest-mcap BAG ... --out DIR
# --config configs/mcap_ingest.yaml).  Fields and why: orca_lerobot/data/mcap_ingest.py (McapIngestConfig).
repo_id: orca/real_mcap
topics:
  # Placeholders: put the hand driver's topic names here (`ros2 bag info BAG` lists them).
  joint_sensors: /orca_hand/joint_states # sensor_msgs/msg/JointState, the 16 finger joint encoders
  motors: /orca_hand/motor_states # sensor_msgs/msg/JointState, all 17 joints from the motors
  commands: /orca_hand/joint_commands # sensor_msgs/msg/JointState, the joint targets sent: `action`
  cube_pose: null # geometry_msgs/msg/PoseStamped (e.g. mocap); set it to get the privileged object pose
# Bag joint name -> project joint name (orca_lerobot/hand.py); names not listed are taken as they are,
# so bags that already use `index_mcp` need no entry.
joint_name_map:
  right_wrist: wrist
  right_index_abd: index_abd
  right_middle_abd: middle_abd
  right_pinky_abd: pinky_abd
  right_ring_abd: ring_abd
  right_thumb_abd: thumb_abd
  right_index_mcp: index_mcp
  right_middle_mcp: middle_mcp
  right_pinky_mcp: pinky_mcp
  right_ring_mcp: ring_mcp
  right_thumb_mcp: thumb_mcp
  right_index_pip: index_pip
  right_middle_pip: middle_pip
  right_pinky_pip: pinky_pip
  right_ring_pip: ring_pip
  right_thumb_pip: thumb_pip
  right_thumb_dip: thumb_dip
time_source: log # log: the recorder's clock, shared by all topics; header: each publisher's header.stamp
max_gap_s: 0.25 # a topic silent for longer than this is refused
# speed (omega* about z, rad/s, signed) and target (p*, m) default to the evaluation protocol's
# command and the task's p* for its cube (orca_lerobot/protocol.py, orca_lerobot/constants.py);
# set them here when the logged hand ran another command.
episode_seconds: null # null: one episode per bag; a number splits bags into episodes of at most this long
# Finite but impossible values are refused, naming key, joint and time (orca_lerobot/data/bounds.py):
bounds:
  rom_margin_rad: 0.35 # past the joint table's ROM by more than this (20 deg) is not a joint angle
  max_joint_speed_rad_s: 100.0 # the whole ROM in one tick is ~40 rad/s; beyond 100 is a unit error
  min_episode_frames: 5 # shorter episodes (0.25 s) have no motion to learn
