"""rover_v0: the beacon line-following e-puck rover (seed 002); see :mod:`robo_arena.envs.rover.env`."""
