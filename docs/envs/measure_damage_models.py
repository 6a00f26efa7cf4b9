"""The damage figures of docs/envs/race.md's damage-model tables:
``python docs/envs/measure_damage_models.py [MODEL ...]`` (every model by default; a few minutes
a model).

Drives BBR cars on ``a_speedway`` and ``oval`` (seed 0, one lap, ``crash="damage"``) under the
damage models named (``threshold``, ``impulse``, ``torcs``): as they are, without their brake,
and flat out (full throttle, no brake: the car rides the walls through the curves), and prints
each car's damage, whether it finished and its race distance; then BBR cars with sensor noise,
k cars a race, and one BBR car whose brake is scaled down.
"""

import os
import sys

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

from robo_arena import race_v0  # noqa: E402
from robo_arena.envs.race.config import DAMAGE_MODELS  # noqa: E402
from robo_arena.envs.race.heuristic import RaceBBR  # noqa: E402

MODELS = tuple(sys.argv[1:]) or DAMAGE_MODELS
for name in MODELS:
    if name not in DAMAGE_MODELS:
        raise SystemExit(f"damage model {name!r} is not one of {', '.join(DAMAGE_MODELS)}")


def race(track: str, damage_model: str, driving: str, n_cars: int = 1) -> list[dict]:
    env = race_v0.parallel_env(n_cars=n_cars, track=track, crash="damage", damage_model=damage_model,
                               max_laps=1, max_steps=3600)
    observations, infos = env.reset(seed=0)
    driver, last = RaceBBR.for_env(env), dict(infos)
    while env.agents:
        actions = driver({agent: observations[agent] for agent in env.agents})
        for action in actions.values():
            if driving in ("no brake", "flat out"):
                action[2] = 0.0
            if driving == "flat out":
                action[1] = 1.0
        observations, _, _, _, infos = env.step(actions)
        last.update(infos)
    return list(last.values())


print("| track | driver | cars | damage_model | damage | finished | race distance (m) |")
print("|---|---|---|---|---|---|---|")
for track in ("a_speedway", "oval"):
    for driving, n_cars in (("BBR", 1), ("BBR", 8), ("no brake", 1), ("flat out", 1)):
        for model in MODELS:
            infos = race(track, model, driving, n_cars)
            damage = ", ".join(f"{info['damage']:.0f}" for info in infos)
            finished = sum(info["finished"] for info in infos)
            distance = ", ".join(f"{info['race_distance']:.0f}" for info in infos) if n_cars == 1 else "-"
            print(f"| {track} | {driving} | {n_cars} | {model} | {damage} | {finished}/{n_cars} | {distance} |")

# Table 4's rows with an imperfect driver: BBR cars with TORCS-level sensor noise on a_speedway,
# k cars a race, seeds 0-2; the damage of the cars that finished, and how many did.
print()
print("| cars a race | damage_model | finishers (of 3 races) | finishers' damage: median, max |")
print("|---|---|---|---|")
for n_cars in (1, 2, 4, 8, 10, 16):
    for model in MODELS:
        damage, finishers, cars = [], 0, 0
        for seed in range(3):
            env = race_v0.parallel_env(n_cars=n_cars, track="a_speedway", crash="damage", damage_model=model,
                                       sensor_noise=1.0, max_laps=1, max_steps=3600)
            observations, infos = env.reset(seed=seed)
            driver, last = RaceBBR.for_env(env), dict(infos)
            while env.agents:
                observations, _, _, _, infos = env.step(driver({a: observations[a] for a in env.agents}))
                last.update(infos)
            cars += n_cars
            for info in last.values():
                if info["finished"]:
                    finishers += 1
                    damage.append(info["damage"])
        damage.sort()
        middle = f"{damage[len(damage) // 2]:.0f}, {damage[-1]:.0f}" if damage else "-"
        print(f"| {n_cars} | {model} | {finishers}/{cars} | {middle} |")

# How hard the car hits turn 3's wall: one BBR car whose brake command is scaled by b (seed 0).
print()
print("| brake scale | damage_model | damage | finished | lap time (s) |")
print("|---|---|---|---|---|")
for scale in (1.0, 0.1, 0.06, 0.04, 0.03, 0.02, 0.01, 0.0):
    for model in MODELS:
        env = race_v0.parallel_env(n_cars=1, track="a_speedway", crash="damage", damage_model=model,
                                   max_laps=1, max_steps=3600)
        observations, infos = env.reset(seed=0)
        driver, info = RaceBBR.for_env(env), infos["car_0"]
        while env.agents:
            action = driver(observations)["car_0"]
            action[2] *= scale
            observations, _, _, _, infos = env.step({"car_0": action})
            info = infos["car_0"]
        lap = f"{sum(info['lap_times']):.1f}" if info["finished"] else "-"
        print(f"| {scale:g} | {model} | {info['damage']:.0f} | {info['finished']} | {lap} |")
