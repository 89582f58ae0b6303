"""The robot: its Pinocchio model and its MuJoCo files."""
