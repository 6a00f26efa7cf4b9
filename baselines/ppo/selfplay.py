"""One role learns against a fixed opponent; alternating rounds give self-play (predator_prey_v0).

SPEC 5: "in predator-prey one side learns against a fixed opponent (BBR or a frozen snapshot)".
The learning role's agents (``predator_i`` or ``prey_i``) are the only PPO slots of
:class:`~baselines.ppo.vec_env.ParallelEnvVecEnv`; the other team is driven through the
adapter's ``opponent_policy`` by one of

* ``"bbr"``: the hand-coded controllers of :mod:`baselines.bbr.predator_prey`, one
  :class:`~baselines.bbr.predator_prey.TeamPolicy` per env copy (the BBR predator keeps
  per-robot state, so copies must not share one), reset at every epoch start;
* a frozen PPO policy (:class:`FrozenPolicy`): a deep copy of an SB3 model's policy, acting
  through ``predict(obs, deterministic=True)``; later training of the model does not change it;
* the path of a checkpoint written by :func:`baselines.ppo.train.save` (loaded, then frozen);
* any callable ``{agent: obs} -> {agent: action}``.

:func:`alternate_selfplay` runs the rounds: round 1 the predator learns against the BBR prey,
round 2 the prey learns against the frozen round-1 predator, round 3 the predator (the same
model, trained further) against the frozen round-2 prey, and so on. :func:`evaluate` plays
seed 004's epochs (switched starts) of a PPO policy against an opponent and returns the
capture rate.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.ppo.config import PPOConfig, default_config

ROLES = ("predator", "prey")


def other_role(role: str) -> str:
    if role not in ROLES:
        raise ValueError(f"role={role!r}; allowed: {ROLES}")
    return ROLES[1 - ROLES.index(role)]


def _copy_policy(policy):
    """An independent copy of an SB3 policy (rebuilt from its constructor arguments + weights)."""
    if hasattr(policy, "_get_constructor_parameters") and hasattr(policy, "state_dict"):
        clone = type(policy)(**policy._get_constructor_parameters())  # noqa: SLF001 SB3 policies offer no public form
        clone.load_state_dict({k: v.detach().clone() for k, v in policy.state_dict().items()})
        return clone.to(policy.device)
    return copy.deepcopy(policy)


class FrozenPolicy:
    """A snapshot of a PPO policy as an opponent: ``{agent: obs} -> {agent: action}``.

    ``source`` is an SB3 model (``.policy`` is copied) or a policy with ``predict``. Actions
    come from ``predict(obs, deterministic=True)`` on the batch of the team's observations.
    """

    def __init__(self, source: Any):
        policy = getattr(source, "policy", source)
        if not hasattr(policy, "predict"):
            raise TypeError(f"FrozenPolicy: {type(source).__name__} has no predict(); pass an SB3 model or policy")
        self.policy = _copy_policy(policy)
        if hasattr(self.policy, "set_training_mode"):
            self.policy.set_training_mode(False)

    def predict(self, obs: np.ndarray, deterministic: bool = True):
        return self.policy.predict(obs, deterministic=deterministic)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(n, obs) -> (n, 2) deterministic actions (the controller interface of baselines.bbr)."""
        return self.policy.predict(np.asarray(obs, dtype=np.float32), deterministic=True)[0]

    def reset(self, n: int = 0) -> None:  # stateless
        pass

    def __call__(self, observations: dict) -> dict:
        agents = list(observations)
        actions = self.act(np.stack([observations[a] for a in agents]))
        return {a: actions[i] for i, a in enumerate(agents)}


class PerCopyOpponent:
    """One opponent per env copy, for opponents with state (the BBR predator's stuck counters).

    :class:`ParallelEnvVecEnv` calls ``opponent_policy`` once per running copy per step, in copy
    order; in predator_prey_v0 the opponent team is alive whenever the copy runs (predators end
    only when every prey is caught, prey when caught, everyone at the time limit), so call
    ``k`` belongs to copy ``k % n_copies``. Each copy's opponent is reset when its env is at cycle 0.
    """

    def __init__(self, policies: Sequence[Callable[[dict], dict]], envs: Sequence[Any]):
        if len(policies) != len(envs):
            raise ValueError("PerCopyOpponent: one policy per env copy")
        self.policies, self.envs = list(policies), list(envs)
        self.calls = 0

    def __call__(self, observations: dict) -> dict:
        c = self.calls % len(self.policies)
        self.calls += 1
        env = self.envs[c]
        stray = set(observations) - set(env.agents)
        if stray:
            raise RuntimeError(f"PerCopyOpponent: call {self.calls - 1} for copy {c} has agents {sorted(stray)} "
                               "that are not alive there; the one-call-per-copy order is broken")
        sim = getattr(env, "sim", None)
        if getattr(sim, "steps", None) == 0 and hasattr(self.policies[c], "reset"):
            self.policies[c].reset()
        return self.policies[c](observations)


def bbr_team(env) -> Callable[[dict], dict]:
    """The BBR predator + prey of predator_prey_v0 for ``env`` (a TeamPolicy: acts by agent name)."""
    from baselines.bbr.predator_prey import TeamPolicy

    team = TeamPolicy.for_env(env)
    team.reset()
    return team


def make_opponent(spec: Any, envs: Sequence[Any]) -> Callable[[dict], dict]:
    """The ``opponent_policy`` for the env copies ``envs`` from ``spec``.

    ``"bbr"`` (one BBR team per copy), a checkpoint path (str or Path ending in ``.zip``), an
    SB3 model or policy (frozen through :class:`FrozenPolicy`), or a callable used as it is.
    """
    if isinstance(spec, str) and spec == "bbr":
        return PerCopyOpponent([bbr_team(env) for env in envs], envs)
    if isinstance(spec, (str, Path)):
        path = Path(spec)
        if not path.exists():
            raise ValueError(f"opponent={str(spec)!r}: not 'bbr' and no such checkpoint file")
        from baselines.ppo.train import load

        return FrozenPolicy(load(path))
    if isinstance(spec, FrozenPolicy):
        return spec
    if hasattr(spec, "predict"):
        return FrozenPolicy(spec)
    if callable(spec):
        return spec
    raise TypeError(f"opponent={spec!r}: expected 'bbr', a checkpoint path, an SB3 model/policy or a callable")


# -- evaluation ---------------------------------------------------------------------------


def evaluate(
    learner: Any,
    role: str = "predator",
    opponent: Any = "bbr",
    env_kwargs: dict | None = None,
    n_epochs: int = 40,
    seed: int = 10_000,
) -> dict:
    """Capture rate of ``learner`` (SB3 model/policy, deterministic) in ``role`` against ``opponent``.

    Plays ``n_epochs`` epochs with switched starts (:func:`baselines.bbr.predator_prey.play_epochs`;
    epoch ``e`` uses ``reset(seed=seed + e)``; the default seed keeps evaluation epochs apart from
    training seeds). ``opponent``: ``"bbr"`` or anything with ``predict`` (frozen PPO).
    Returns play_epochs' dict (``capture_rate``, fitnesses, ``mean_time_to_contact``).
    """
    from baselines.bbr.predator_prey import PredatorBBR, PreyBBR, TeamPolicy, play_epochs
    from robo_arena import predator_prey_v0

    kwargs = dict(default_config("predator_prey_v0").env_kwargs if env_kwargs is None else env_kwargs)
    env = predator_prey_v0.parallel_env(**kwargs)
    cfg = env.config
    learner = learner if isinstance(learner, FrozenPolicy) else FrozenPolicy(learner)
    if isinstance(opponent, str) and opponent == "bbr":
        opp = (PreyBBR if role == "predator" else PredatorBBR)(cfg.rod_fov, cfg.light_sensors)
    else:
        opp = opponent if isinstance(opponent, FrozenPolicy) else FrozenPolicy(opponent)
    predator, prey = (learner, opp) if role == "predator" else (opp, learner)
    try:
        return play_epochs(env, TeamPolicy(predator, prey, cfg.n_predators, cfg.n_prey), n_epochs, seed)
    finally:
        env.close()


# -- alternating rounds -------------------------------------------------------------------


@dataclasses.dataclass
class SelfPlayRound:
    """One round: ``role`` learned for ``steps`` SB3 timesteps against ``opponent``."""

    index: int
    role: str
    opponent: str
    steps: int
    curve: Any  # baselines.ppo.train.LearningCurve
    policy: FrozenPolicy  # the learner's snapshot at the end of the round
    wall_s: float


@dataclasses.dataclass
class SelfPlayResult:
    rounds: list[SelfPlayRound]
    models: dict[str, Any]  # role -> the latest MaskedPPO of that role (None if it never learned)

    @property
    def curves(self) -> list:
        return [r.curve for r in self.rounds]


def _continue_training(model, env: str, config: PPOConfig, opponent: Any, callback=None):
    """Train an existing model further on a fresh VecEnv (new opponent); returns its curve."""
    from baselines.ppo.train import CurveCallback, LearningCurve, describe_opponent, make_vec_env

    vec_env = make_vec_env(env, config, opponent)
    curve = LearningCurve()
    try:
        model.set_env(vec_env)
        if config.seed is not None:
            model.set_random_seed(config.seed)  # torch, numpy, action space and the env copies
        callbacks = [CurveCallback(curve, config.total_timesteps, config.progress_bar)]
        if callback is not None:
            callbacks.append(callback)
        model.learn(total_timesteps=config.total_timesteps, callback=callbacks, reset_num_timesteps=False,
                    tb_log_name="ppo")
        model.robo_arena_ppo = {"env_name": env, "config": config.to_dict(),
                                "opponent": describe_opponent(opponent)}
    finally:
        vec_env.close()
    return curve


def alternate_selfplay(
    rounds: int,
    steps_per_round: int,
    config: PPOConfig | None = None,
    first_role: str = "predator",
    first_opponent: Any = "bbr",
    continue_training: bool = True,
    callback=None,
    env: str = "predator_prey_v0",
) -> SelfPlayResult:
    """Alternate the learning role: round 1 ``first_role`` vs ``first_opponent``, then each round
    the other role learns against the frozen snapshot of the previous round's learner.

    :param rounds: number of rounds (>= 1).
    :param steps_per_round: SB3 timesteps (slot-steps) per round.
    :param config: base config (default ``PPO_DEFAULTS["predator_prey_v0"]``); ``role``,
        ``total_timesteps`` and ``seed`` are set per round (round ``r`` uses ``seed + r``).
    :param continue_training: a role's model keeps learning in its later rounds (True) or
        starts afresh each round (False).
    :returns: :class:`SelfPlayResult` with per-round curves and snapshots and the last model
        of each role.
    """
    import time

    from baselines.ppo.train import describe_opponent, train_ppo

    if not isinstance(rounds, int) or rounds < 1:
        raise ValueError(f"rounds={rounds!r}; must be an integer >= 1")
    base = default_config(env) if config is None else config
    role = first_role
    other_role(role)  # validates
    opponent: Any = first_opponent
    label = first_opponent if isinstance(first_opponent, str) else describe_opponent(first_opponent)
    models: dict[str, Any] = {r: None for r in ROLES}
    done: list[SelfPlayRound] = []
    for index in range(rounds):
        cfg = base.replace(role=role, total_timesteps=steps_per_round,
                           seed=None if base.seed is None else base.seed + index)
        t0 = time.perf_counter()
        if continue_training and models[role] is not None:
            model = models[role]
            curve = _continue_training(model, env, cfg, opponent, callback)
        else:
            model, curve = train_ppo(env, cfg, callback=callback, opponent=opponent)
        models[role] = model
        snapshot = FrozenPolicy(model)
        done.append(SelfPlayRound(index + 1, role, str(label), steps_per_round, curve, snapshot,
                                  round(time.perf_counter() - t0, 3)))
        opponent, label, role = snapshot, f"frozen round-{index + 1} {role}", other_role(role)
    return SelfPlayResult(done, models)
