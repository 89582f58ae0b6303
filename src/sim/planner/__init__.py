"""The walking pattern generator: a basis-function linear MPC over the LIPM, at 10 Hz."""
