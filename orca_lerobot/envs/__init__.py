"""The cube-rotation task as a LeRobot env: ``lerobot-eval --env.type=orca_cube``."""
