"""The 1 kHz layer: reference interpolation, stabiliser and whole-body IK."""
