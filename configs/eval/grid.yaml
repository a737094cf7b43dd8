# The robustness grid: each condition changes the training-world simulation of the evaluation
# protocol (orca_lerobot/protocol.py) by the SimConfig fields it names (the same keys as
# --sim.* of train-teacher). A range [a, a] fixes a randomized parameter at a. Ranges and their
# sources: the paper's randomization (orca_lerobot/sim/randomize.py) and its ends, or twice it.
conditions:
  nominal: {}
  # cube size: the paper's cubes and the sizes in between (the task draws 45-65 mm in training)
  cube_45: {cube_size_mm: 45}
  cube_50: {cube_size_mm: 50}
  cube_60: {cube_size_mm: 60}
  cube_65: {cube_size_mm: 65}
  # cube material (the paper: object friction 0.3-1.0; the contact is the average with the hand)
  cube_friction_low: {randomization: {cube_friction: [0.3, 0.3]}}
  cube_friction_high: {randomization: {cube_friction: [1.0, 1.0]}}
  cube_mass_x0.5: {randomization: {cube_mass_scale: [0.5, 0.5]}}
  cube_mass_x1.5: {randomization: {cube_mass_scale: [1.5, 1.5]}}
  # the hand at both ends of its randomization (friction 0.8-2.0x, stiffness 0.75-1.5x)
  hand_friction_x0.8: {randomization: {hand_friction_scale: [0.8, 0.8]}}
  hand_friction_x2.0: {randomization: {hand_friction_scale: [2.0, 2.0]}}
  actuator_weak: {randomization: {kp_scale: [0.75, 0.75]}}
  actuator_strong: {randomization: {kp_scale: [1.5, 1.5]}}
  # sensing: twice the sensor noise of the joint-sensor and motor-encoder models
  sensor_noise_x2:
    joint_sensor: {noise_std: 0.008, bias_std: 0.02, vel_noise_std: 0.1}
    motor_encoder: {noise_std: 0.004, offset_std: 0.04}
  # one more control step of latency than training ever draws (training: 0-1)
  latency_plus1: {task: {latency_steps: 2, latency_min: 2}}
  # random pushes on the cube, twice as often as in training
  pushes: {task: {push: {prob: 0.02}}}
  # commands: the protocol's speed and direction replaced (the cube of the nominal cell)
  command_+0.5: {command: {speed: 0.5, direction: "+z"}}
  command_-0.5: {command: {speed: 0.5, direction: "-z"}}
  command_+1.0: {command: {speed: 1.0, direction: "+z"}}
  command_-1.0: {command: {speed: 1.0, direction: "-z"}}
  command_+1.5: {command: {speed: 1.5, direction: "+z"}}
  command_-1.5: {command: {speed: 1.5, direction: "-z"}}
