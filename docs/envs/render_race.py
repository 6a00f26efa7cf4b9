"""Regenerate the pictures of docs/envs/race.md: ``python docs/envs/render_race.py``."""

import os
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import imageio.v2 as imageio  # noqa: E402

from baselines.bbr.race import RaceBBR  # noqa: E402
from robo_arena import race_v0  # noqa: E402

HERE = Path(__file__).parent

for track, steps in (("circuit", 150), ("oval", 300), ("random", 150)):
    env = race_v0.parallel_env(n_cars=8, track=track, render_mode="rgb_array", max_laps=5)
    driver = RaceBBR.for_env(env)
    observations, _ = env.reset(seed=3)
    for _ in range(steps):
        observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))
    imageio.imwrite(HERE / f"race_{track}.png", env.render())
    env.close()
    print("wrote", HERE / f"race_{track}.png")

# Seed 003's circuit with the kinematic car: 10 cars (one GA generation) after 8 s, BBR-driven.
env = race_v0.parallel_env(n_cars=10, track="kth_circuit", dynamics="kinematic", render_mode="rgb_array", max_laps=5)
driver = RaceBBR.for_env(env)
observations, _ = env.reset(seed=3)
for _ in range(160):
    observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))
imageio.imwrite(HERE / "race_kth_circuit.png", env.render())
env.close()
print("wrote", HERE / "race_kth_circuit.png")

# Seed 000's A-Speedway reconstruction: 8 cars 20 s after the start (the field nearing turn 2), BBR-driven.
env = race_v0.parallel_env(n_cars=8, track="a_speedway", crash="damage", render_mode="rgb_array", max_laps=1)
driver = RaceBBR.for_env(env)
observations, _ = env.reset(seed=3)
for _ in range(400):
    observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))
imageio.imwrite(HERE / "race_a_speedway.png", env.render())
env.close()
print("wrote", HERE / "race_a_speedway.png")
