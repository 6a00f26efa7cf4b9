"""Many races of one race_v0 configuration side by side: the race's public batch API.

:func:`robo_arena.race_v0.batch_env` (``batch_env(n_races=R, **race_v0 arguments)``) returns a
:class:`RaceBatch`: R independent races of ``n_cars`` cars each, driven with numpy arrays
instead of PettingZoo dicts. Car ``i`` (0 .. ``n`` - 1, ``n = n_races * cars_per_race``) is car
``i % cars_per_race`` of race ``i // cars_per_race`` (``race[i]``). Every car of every race is
stepped by one call (``step(controls)`` with an ``(n, 4)`` array: steer, throttle, brake, gear),
and one call observes them (``observe()``): that is what makes many small races cheap.

A race of a batch follows race_v0's rules (laps, crashes, damage, the stall rule, rewards), with
these differences:

* the time limit is the caller's to apply: ``race_steps`` (per race) and ``car_steps`` (per car)
  count the control steps, nothing truncates;
* one generator (passed to ``reset``) serves every race;
* the physics sub-step count of a control step follows the fastest car of all races, so a race
  of a batch is not bit-identical to the same race run alone (it is with ``n_races=1``, or when
  every race is driven alike);
* ``track="random"`` is refused for more than one race (every race needs the same track) and
  ``render_mode`` must be None.

Races restart on their own (:meth:`RaceBatch.reset_races`), and with ghost cars
(``car_collisions=False``) single cars too (:meth:`RaceBatch.reset_cars`). Every ``reset``,
``reset_races``, ``reset_cars`` and ``step`` counts as a simulation call
(:func:`robo_arena.sim.parallel_env.simulation_calls`), so the harness's monitor sees a batch
that a method drives behind its back.

:func:`observe_batches` observes several batches on one track in one sensor call, equal to
their ``observe()`` results stacked.
"""

from __future__ import annotations

import numpy as np

from robo_arena.envs.race.env import RaceEnv, car_infos
from robo_arena.envs.race.simulation import RaceSimulation, StepEvents, observe_races
from robo_arena.envs.race.tracks import Track

__all__ = ["RaceBatch", "StepEvents", "observe_batches"]


class RaceBatch:
    """``n_races`` races of ``env``'s configuration side by side (see the module docstring).

    ``env`` is the race_v0 environment that describes every race (its ``config``, spaces and
    ``possible_agents``); it is never reset or stepped by the batch. Build one with
    :func:`robo_arena.race_v0.batch_env`.

    Per-car arrays (shape ``(n,)``, valid after :meth:`reset`; read them, never write them):
    ``alive`` (still racing), ``crashed``, ``finished``, ``stalled`` (ended by the stall rule),
    ``lap``, ``clean_laps`` (laps since the last contact), ``damage``, ``car_steps`` (control
    steps since the car's start), ``race`` (the car's race), ``position`` (n, 2), ``heading``,
    ``velocity`` (n, 2); ``lap_times`` (a list of each car's lap times in s). Per race:
    ``race_steps`` (control steps since the race's start).
    """

    def __init__(self, env: RaceEnv, n_races: int = 1):
        if env.config.render_mode is not None:
            raise ValueError(f"RaceBatch: render_mode must be None (a batch of races has no single picture), "
                             f"got {env.config.render_mode!r}")
        self.env = env
        self._sim = RaceSimulation(env.config, n_races=n_races)  # checks n_races and the track

    # ------------------------------------------------------------------ shape
    @property
    def config(self):
        """The race_v0 configuration (:class:`~robo_arena.envs.race.config.RaceConfig`) of every race."""
        return self._sim.config

    @property
    def n_races(self) -> int:
        return self._sim.n_races

    @property
    def cars_per_race(self) -> int:
        return self._sim.cars_per_race

    @property
    def n(self) -> int:
        """Cars of all races: ``n_races * cars_per_race``."""
        return self._sim.n

    @property
    def race(self) -> np.ndarray:
        """(n,) the race of each car."""
        return self._sim.race

    @property
    def dt(self) -> float:
        """Seconds of one control step (1 / ``control_hz``)."""
        return self._sim.dt

    @property
    def track(self) -> Track | None:
        """The track every race runs on (None before the first reset)."""
        return self._sim.track

    @property
    def race_length(self) -> float:
        """Metres of a whole race: ``max_laps`` laps of the track (see :attr:`RaceEnv.race_length`)."""
        return self._sim.race_length

    # ------------------------------------------------------- per-car state
    @property
    def alive(self):
        """(n,) bool: the car is still racing."""
        return self._sim.alive

    @property
    def crashed(self):
        """(n,) bool: the car was destroyed."""
        return self._sim.crashed

    @property
    def finished(self):
        """(n,) bool: the car completed ``max_laps`` laps."""
        return self._sim.finished

    @property
    def stalled(self):
        """(n,) bool: the car was ended by the stall rule (``stall_distance``)."""
        return self._sim.stalled

    @property
    def lap(self):
        """(n,) laps completed."""
        return self._sim.lap

    @property
    def clean_laps(self):
        """(n,) laps completed since the car's last contact."""
        return self._sim.clean_laps

    @property
    def damage(self):
        """(n,) damage points (``crash="damage"``)."""
        return self._sim.damage

    @property
    def car_steps(self):
        """(n,) control steps since each car's start (its lap clock)."""
        return self._sim.car_steps

    @property
    def race_steps(self):
        """(n_races,) control steps since each race's start."""
        return self._sim.race_steps

    @property
    def steps(self):
        """Control steps since the last :meth:`reset`."""
        return self._sim.steps

    @property
    def position(self):
        """(n, 2) metres."""
        return self._sim.position

    @property
    def heading(self):
        """(n,) radians."""
        return self._sim.heading

    @property
    def velocity(self):
        """(n, 2) m/s."""
        return self._sim.velocity

    @property
    def lap_times(self):
        """Each car's lap times in seconds (a list of lists)."""
        return self._sim.lap_times

    # ----------------------------------------------------------------- control
    def reset(self, rng: np.random.Generator) -> None:
        """Start every race anew from ``rng`` (which later restarts continue)."""
        self._sim.reset(rng)

    def reset_races(self, races, rng: np.random.Generator) -> None:
        """Start the given races (indices) anew, on the same track, while the others go on.

        Their cars return to the start at rest and racing, with laps, damage and distances
        cleared; ``race_steps`` of those races restarts at 0. ``rng`` draws what a reset draws
        (the phase of a spread start), race by race in increasing race order.
        """
        self._sim.reset_races(races, rng)

    def reset_cars(self, cars, rng: np.random.Generator) -> None:
        """Start the given cars (indices) anew, each on its own, while every other car goes on.

        Only with ``car_collisions=False`` (ValueError otherwise): a car returns to its own grid
        place (a spread start draws one phase per car from ``rng``), at rest and racing, with
        its laps, damage, distances and ``car_steps`` cleared; ``race_steps`` is left alone.
        """
        self._sim.reset_cars(cars, rng)

    def retire_races(self, races) -> None:
        """Take every car of the given races out of the race: they stop where they are, stop
        colliding and are no longer sensed (``crashed`` and ``finished`` stay as they are);
        :meth:`reset_races` brings them back. No physics: not a simulation call."""
        self._sim.retire_races(races)

    def step(self, controls: np.ndarray) -> StepEvents:
        """Advance every race one control step. ``controls`` (n, 4): steer, throttle, brake,
        gear (the gear only with ``gearbox="manual"``), as race_v0's continuous actions;
        rows of cars no longer racing are ignored. Returns what the step did, per car."""
        return self._sim.step(controls)

    # ----------------------------------------------------------------- queries
    def observe(self, rows: np.ndarray | None = None) -> np.ndarray:
        """(n, obs_size) float32 observations of every car (retired cars' rows included), or
        of the cars ``rows`` only (the sensors then run for those cars alone; with sensor
        noise the draws differ from a full call's)."""
        return self._sim.observe(rows)

    def distance(self) -> np.ndarray:
        """(n,) metres covered along the centreline since each car's start (net of reversing)."""
        return self._sim.distance()

    def race_distance(self) -> np.ndarray:
        """(n,) metres along the centreline from the start line (negative on the grid behind it):
        race_v0's ``info["race_distance"]``."""
        return self._sim.race_distance()

    def race_positions(self, rows: np.ndarray | None = None) -> np.ndarray:
        """(n,) 1-based positions by race distance within each car's race, or those of ``rows``."""
        return self._sim.race_positions(rows)

    def infos(self, rows) -> list[dict]:
        """race_v0's info dicts (``lap``, ``distance``, ``crashed``, ...) of the cars ``rows``."""
        return car_infos(self._sim, list(rows))


def observe_batches(batches: list[RaceBatch]) -> np.ndarray:
    """Observations of every car of several batches on one track with one sensor preset, in
    one sensor call: equal to ``np.concatenate([batch.observe() for batch in batches])``."""
    return observe_races([batch._sim for batch in batches])  # noqa: SLF001 (this module's own class)
