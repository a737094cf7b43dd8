# ROS 2 MCAP bags in the layout public ORCA ROS 2 bridges use (OpenTeach's ORCA link and its
# orca_hardware_node): orca-lerobot ingest-mcap BAG ... --out DIR --config configs/mcap_ingest_orca_ros2.yaml
#   /orca_hand/joint_states  sensor_msgs/msg/JointState: orca-core's joint names, radians (orca-core's
#                            get_joint_pos, i.e. the motor-derived angles: it is both the joint and the
#                            motor state here, so observation.joint_pos equals observation.motor_pos)
#   /orca_hand/command       std_msgs/msg/Float64MultiArray: 17 radians in orca-core's joint_ids order,
#                            the targets sent to the hand: the dataset's `action`
# Fields and why: orca_lerobot/data/mcap_ingest.py (McapIngestConfig).
repo_id: orca/real_ros2
topics:
  joint_sensors: /orca_hand/joint_states
  motors: /orca_hand/joint_states
  commands: /orca_hand/command
  command_type: float64_multiarray
  cube_pose: null # geometry_msgs/msg/PoseStamped (e.g. mocap); set it to get the privileged object pose
# orca-core v1 config.yaml's joint_ids: the order of the command array
command_joint_order: [thumb_mcp, thumb_abd, thumb_pip, thumb_dip, index_abd, index_mcp, index_pip, middle_abd,
  middle_mcp, middle_pip, ring_abd, ring_mcp, ring_pip, pinky_abd, pinky_mcp, pinky_pip, wrist]
joint_name_map: {} # orca-core's joint names are the project's
time_source: log # the command array has no header: the recorder's clock for every topic
max_gap_s: 0.25
episode_seconds: null
bounds:
  rom_margin_rad: 0.35
  max_joint_speed_rad_s: 100.0
  min_episode_frames: 5
