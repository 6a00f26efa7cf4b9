"""Typed PPO configuration (CleanRL style: one dataclass, a docstring per field) and per-env defaults."""

from __future__ import annotations

import ast
import dataclasses
import inspect
from dataclasses import dataclass, field
from typing import Any


@dataclass
class PPOConfig:
    """Everything a PPO run needs; ``PPO_DEFAULTS[env_name]`` holds the tuned defaults."""

    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of the environment's ``parallel_env(...)``."""
    n_envs: int = 2
    """Copies of the environment stepped together; VecEnv slots = n_envs x agents per copy."""
    batched: bool = False
    """race_v0 only: run the n_envs copies as races side by side in one simulation
    (:class:`~baselines.ppo.race_vec_env.RaceVecEnv`: one physics and sensor call per step for
    every car, several times cheaper per car-step) instead of one race_v0 each."""
    total_timesteps: int = 200_000
    """Training budget in VecEnv slot-steps (SB3's count: every slot every step, waiting slots included)."""
    n_steps: int = 256
    """Steps per slot per rollout; a rollout holds n_steps x slots rows."""
    batch_size: int = 512
    """Minibatch size (rows) of the PPO update."""
    n_epochs: int = 5
    """Passes over each rollout in the PPO update."""
    learning_rate: float = 3e-4
    """Adam learning rate (constant)."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clipping parameter epsilon."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient."""
    vf_coef: float = 0.5
    """Value loss coefficient."""
    max_grad_norm: float = 0.5
    """Gradient clipping norm."""
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    """Hidden layers of the policy and the value networks (separate); seed 003 used 2 x 64."""
    activation: str = "tanh"
    """Hidden activation: tanh or relu."""
    seed: int | None = 0
    """Seed of torch, numpy, the action space and the env copies (copy c gets seed + c); None: random."""
    device: str = "cpu"
    """Torch device; the networks are small, so cpu is fastest."""
    torch_threads: int = 1
    """torch.set_num_threads; 1 keeps runs bit-reproducible and is fastest for 2 x 64 networks."""
    tensorboard_log: str | None = None
    """Directory for TensorBoard event files (needs the tensorboard package); None: off."""
    progress_bar: bool = True
    """Show a tqdm progress bar with the running mean distance / return."""
    verbose: int = 0
    """SB3 verbosity: 0 quiet, 1 prints the training table every rollout."""
    role: str | None = None
    """Learning role in a team env: agents named <role>_<i> (e.g. predator, prey) share the policy; None: every agent."""
    opponent: str = "bbr"
    """Driver of the other team when role is set: bbr (hand-coded) or the path of a save()d PPO checkpoint."""

    def __post_init__(self) -> None:
        for name in ("n_envs", "total_timesteps", "n_steps", "n_epochs", "torch_threads"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"PPOConfig.{name}={value!r}; must be an integer >= 1")
        if not isinstance(self.batch_size, int) or self.batch_size < 2:
            raise ValueError(f"PPOConfig.batch_size={self.batch_size!r}; must be an integer >= 2")
        for name, low, high in (("gamma", 0.0, 1.0), ("gae_lambda", 0.0, 1.0), ("clip_range", 0.0, 10.0)):
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f"PPOConfig.{name}={value!r}; allowed: [{low}, {high}]")
        if self.learning_rate <= 0:
            raise ValueError(f"PPOConfig.learning_rate={self.learning_rate!r}; must be > 0")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"PPOConfig.activation={self.activation!r}; allowed: {sorted(ACTIVATIONS)}")
        if self.role is not None and (not isinstance(self.role, str) or not self.role):
            raise ValueError(f"PPOConfig.role={self.role!r}; must be None or an agent-name prefix such as 'predator'")
        if not isinstance(self.opponent, str) or not self.opponent:
            raise ValueError(f"PPOConfig.opponent={self.opponent!r}; must be 'bbr' or a checkpoint path")
        if not isinstance(self.batched, bool):
            raise ValueError(f"PPOConfig.batched={self.batched!r}; must be True or False")
        if not self.net_arch or any(not isinstance(w, int) or w < 1 for w in self.net_arch):
            raise ValueError(f"PPOConfig.net_arch={self.net_arch!r}; must be a non-empty list of positive ints")

    def replace(self, **changes) -> "PPOConfig":
        """A copy with some fields changed; ``env_kwargs`` entries are merged, not replaced."""
        if "env_kwargs" in changes:
            changes["env_kwargs"] = {**self.env_kwargs, **changes["env_kwargs"]}
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "PPOConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"PPOConfig: unknown fields {unknown}; allowed: {sorted(names)}")
        return cls(**data)


ACTIVATIONS = {"tanh", "relu"}

# Per-environment defaults. race_v0 (choices measured on `circuit`, see docs/baselines/ppo.md):
# * reward="progress": metres along the centreline. seed 003's "kth" reward (+1 a step) pays a
#   car that stands still as much as one that drives, so distance does not have to rise.
# * sensors="lasers7", action_type="discrete": seed 003's 8 inputs and 3 x 3 actions; a
#   categorical policy explores steering/throttle combinations faster than a Gaussian on
#   [steer, accel, brake].
# * car_collisions=False: ghost cars, as in race-clean-laps-v0; the 8 cars are 8 independent
#   samples of the same policy, and the car count stays a throughput knob.
#
# predator_prey_v0 (seed 004's arena of Fig. 1B; see the predator-prey section of
# docs/baselines/ppo.md for the measured curve):
# * role="predator", opponent="bbr": the predator learns against the hand-coded BBR prey (SPEC 5:
#   one side learns against a fixed opponent); baselines/ppo/selfplay.py alternates the roles.
# * reward="shaped", shaping_scale=2: Eq. 4's fitness arrives once, at capture or at the 200th
#   cycle; the potential-based distance term (2 x metres closed on the prey, at most about
#   0.03 a cycle, about 0.8 over a whole approach) gives a gradient from the first rollout
#   without changing which policies are optimal, and stays below the capture reward (up to 1).
# * n_envs=4 copies x 1 predator = 4 slots, n_steps=512: a rollout of 2048 rows is about ten
#   200-cycle epochs, so every update sees both start sides (the harness swaps them) and
#   several captures; batch_size=256, n_epochs=10 (SB3's defaults) reuse these few, costly
#   rows (the env step, not the update, dominates the cost of a rollout).
# * gamma=0.99: a horizon of about 100 cycles, half an epoch, long enough to value a capture
#   from across the arena (0.6 m at 8 mm a cycle is about 75 cycles).
# * ent_coef=0.0, net_arch=[64, 64], tanh: SB3's Gaussian defaults; 18 inputs, 2 wheels.
#
# rover_v0 and phototaxis_v0 (single-robot tasks rover-route-v0 and phototaxis-v0):
# * reward="progress": the dense shaping each environment documents (fraction of the correct
#   route / of the start distance to the light gained, +1 at the goal); the "fitness" reward of
#   the seeds arrives once, at the episode's end.
# * rover: sensors="all8" (all 8 proximity sensors: the detour around a box needs the side ones);
#   episodes of up to 940 steps (60 s at 64 ms), so n_envs=8 x n_steps=256 = 2048 rows is about
#   three episodes' worth, gamma=0.995 (a horizon of ~200 steps, 13 s: the junction is ~5 s away).
# * phototaxis: action_type="angle" (seed 001's idealised deviation, one output); 200-step
#   episodes, n_envs=8 x n_steps=128 = 2048 rows = about ten new layouts an update.
PPO_DEFAULTS: dict[str, PPOConfig] = {
    "race_v0": PPOConfig(
        env_kwargs=dict(
            track="circuit",
            n_cars=8,
            sensors="lasers7",
            action_type="discrete",
            reward="progress",
            car_collisions=False,
            max_steps=1000,
        ),
        n_envs=2,
        n_steps=256,
        batch_size=512,
        n_epochs=5,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.0,
        net_arch=[64, 64],
    ),
    "predator_prey_v0": PPOConfig(
        env_kwargs=dict(
            arena="obstacles",
            n_predators=1,
            n_prey=1,
            reward="shaped",
            shaping_scale=2.0,
            max_cycles=200,
        ),
        role="predator",
        opponent="bbr",
        n_envs=4,
        total_timesteps=200_000,
        n_steps=512,
        batch_size=256,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.0,
        net_arch=[64, 64],
    ),
    "rover_v0": PPOConfig(
        env_kwargs=dict(n_rovers=1, sensors="all8", reward="progress", max_seconds=60.0),
        n_envs=8,
        total_timesteps=300_000,
        n_steps=256,
        batch_size=256,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=0.995,
        gae_lambda=0.95,
        ent_coef=0.0,
        net_arch=[64, 64],
    ),
    "phototaxis_v0": PPOConfig(
        env_kwargs=dict(n_robots=1, action_type="angle", reward="progress", n_obstacles=10, max_steps=200),
        n_envs=8,
        total_timesteps=200_000,
        n_steps=128,
        batch_size=256,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.0,
        net_arch=[64, 64],
    ),
}


def default_config(env_name: str) -> PPOConfig:
    """A fresh copy of ``PPO_DEFAULTS[env_name]``."""
    if env_name not in PPO_DEFAULTS:
        raise ValueError(f"no PPO defaults for env {env_name!r}; known: {sorted(PPO_DEFAULTS)}")
    return PPO_DEFAULTS[env_name].replace()


def field_docs(cls: type = PPOConfig) -> dict[str, str]:
    """Field name -> its docstring (the string literal under the field), for --help."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    docs: dict[str, str] = {}
    for node, after in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = after.value.value.strip()
    return docs
