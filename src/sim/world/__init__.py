"""The simulated world: MuJoCo physics, sensors and what can go wrong in them."""
