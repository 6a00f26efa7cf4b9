"""race_v0's ``damage_model``: "threshold" (the default, every published trajectory) and
"impulse" (every contact's impulse costs damage, so riding a wall does)."""

import pytest

from robo_arena import race_v0
from robo_arena.envs.race import simulation
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.heuristic import RaceBBR


def _race(damage_model, flat_out: bool, n_cars: int = 1) -> list[dict]:
    """BBR cars on a_speedway with crash="damage"; ``flat_out``: full throttle, no brake (the
    car rides the walls through the curves). Returns each car's last info."""
    env = race_v0.parallel_env(n_cars=n_cars, track="a_speedway", crash="damage", damage_model=damage_model,
                               max_laps=1, max_steps=3000)
    observations, infos = env.reset(seed=0)
    driver, last = RaceBBR.for_env(env), dict(infos)
    while env.agents:
        actions = driver({agent: observations[agent] for agent in env.agents})
        if flat_out:
            for action in actions.values():
                action[1], action[2] = 1.0, 0.0
        observations, _, _, _, infos = env.step(actions)
        last.update(infos)
    return list(last.values())


def test_default_is_the_threshold_model():
    assert RaceConfig().damage_model == "threshold"
    assert race_v0.parallel_env().unwrapped.config.damage_model == "threshold"


@pytest.mark.parametrize("damage_model", ["threshold", "impulse"])
def test_a_clean_lap_costs_no_damage(damage_model):
    (info,) = _race(damage_model, flat_out=False)
    assert info["finished"] and info["damage"] == 0.0


def test_wall_riding_costs_more_under_the_impulse_model():
    (threshold,) = _race("threshold", flat_out=True)
    (impulse,) = _race("impulse", flat_out=True)
    for info in (threshold, impulse):
        assert info["crashed"] and not info["finished"] and info["damage"] >= 10000.0
    # under the threshold model the flat-out car survives turns 1 and 2 on the walls and dies at
    # turn 3's impact; under the impulse model riding the walls of turns 1 and 2 removes it
    assert threshold["race_distance"] > 1250.0
    assert impulse["race_distance"] < 800.0


def test_impulse_damage_is_the_summed_contact_impulse(monkeypatch):
    """0.1 point per N s of every contact, however small (a sub-threshold contact costs too)."""
    seen = []
    original = simulation.RaceSimulation._handle_contacts

    def spy(self, *args):
        for log in self.contacts:
            seen.extend(contact.impulse for contact in log.contacts)
        return original(self, *args)

    monkeypatch.setattr(simulation.RaceSimulation, "_handle_contacts", spy)
    (info,) = _race("impulse", flat_out=True)
    assert seen and min(seen) < simulation.DAMAGE_IMPULSE_THRESHOLD
    # every contact here is car-wall (one car), so the car's damage is 0.1 x the sum
    assert info["damage"] == pytest.approx(simulation.IMPULSE_DAMAGE_PER_IMPULSE * sum(seen), rel=1e-9)


def test_bad_damage_model_names_the_argument_and_the_choices():
    with pytest.raises(ValueError, match=r"damage_model='torcs' is not allowed; allowed: one of 'threshold', 'impulse'"):
        race_v0.parallel_env(damage_model="torcs")
    with pytest.raises(ValueError, match="damage_model"):
        race_v0.parallel_env(damage_model=None)
