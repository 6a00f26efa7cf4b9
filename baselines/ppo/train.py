"""Train SB3 PPO with parameter sharing on a robo_arena environment.

    python -m baselines.ppo.train --env race_v0 --total-timesteps 300000 --save runs/ppo_race.zip
    python -m baselines.ppo.train --env predator_prey_v0 --role prey --opponent runs/predator.zip
    python -m baselines.ppo.train --help

``train_ppo(env, config)`` returns ``(model, curve)``: a :class:`~baselines.ppo.masked.MaskedPPO`
and a :class:`LearningCurve` with one record per finished episode of an env copy (mean distance,
return, crashes, laps). ``save(model, path)`` / ``load(path)`` use SB3's zip format; ``load``
never unpickles: every pickled entry of the zip is replaced by an object rebuilt from the
run's configuration (stored as plain JSON in the same zip), and the weights are read with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
import time
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import ConstantSchedule

from baselines.ppo.config import PPOConfig, default_config, field_docs
from baselines.ppo.masked import MaskedPPO, MaskedRolloutBuffer, live_mask
from baselines.ppo.race_vec_env import RaceVecEnv
from baselines.ppo.vec_env import ParallelEnvVecEnv
from robo_arena.sim.validation import check_output_file, integer, number
from robo_arena.errors import UserError

CONFIG_KEY = "robo_arena_ppo"  # the zip's data entry holding {"env_name", "config"} as plain JSON


def env_factories() -> dict[str, Callable[..., Any]]:
    """Environment name -> ``parallel_env`` factory."""
    from robo_arena import phototaxis_v0, predator_prey_v0, race_v0, rover_v0

    return {
        "race_v0": race_v0.parallel_env,
        "predator_prey_v0": predator_prey_v0.parallel_env,
        "rover_v0": rover_v0.parallel_env,
        "phototaxis_v0": phototaxis_v0.parallel_env,
    }


def role_agents(env, role: str) -> list[str]:
    """The agents of ``env`` named ``<role>_<i>`` (the learning role's slots)."""
    agents = [a for a in env.possible_agents if a.rsplit("_", 1)[0] == role]
    if not agents:
        roles = sorted({a.rsplit("_", 1)[0] for a in env.possible_agents})
        raise ValueError(f"role={role!r}: no agent named {role}_<i>; roles of this env: {roles}")
    return agents


def make_vec_env(
    env: str | Callable[[], Any],
    config: PPOConfig,
    opponent: Any = None,
    reset_below: int = 1,
    spare_copies: int = 0,
    restart: str = "race",
) -> ParallelEnvVecEnv | RaceVecEnv:
    """``config.n_envs`` copies of the env (a name from :func:`env_factories`, or a factory).

    With ``config.role`` set, only the agents ``<role>_<i>`` get slots and the other team is
    driven by ``opponent`` (default ``config.opponent``), resolved by
    :func:`baselines.ppo.selfplay.make_opponent`: ``"bbr"``, a checkpoint path, an SB3 model or
    policy (frozen: ``predict(obs, deterministic=True)``) or a ``{agent: obs} -> {agent: action}``
    callable.

    ``reset_below`` (default 1: off) is :class:`ParallelEnvVecEnv`'s early-reset option: a copy
    resets once fewer than that many of its agents are still running, the rest truncated.
    ``spare_copies`` (default 0: off; not with ``config.role``) recycles the slots of ended agents:
    that many extra copies start new episodes in them (episodes are not shortened).

    ``config.batched`` (race_v0 only) returns a :class:`~baselines.ppo.race_vec_env.RaceVecEnv`:
    the copies as races of one simulation, with the same slot semantics (``spare_copies``
    becomes its ``spare_races``). ``restart="car"`` (batched only; default ``"race"``) restarts
    each car in its slot as soon as it ends, so no slot waits (RaceVecEnv's car restarts).
    """
    if config.batched:
        if env != "race_v0" or config.role is not None or reset_below != 1:
            raise ValueError(
                f"PPOConfig.batched=True runs race_v0 copies as one batched race (RaceVecEnv); env={env!r}, "
                f"role={config.role!r}, reset_below={reset_below} given, but it needs env='race_v0', no role "
                "and reset_below=1"
            )
        return RaceVecEnv(config.env_kwargs, n_races=config.n_envs, spare_races=spare_copies, restart=restart)
    if restart != "race":
        raise ValueError(f"restart={restart!r} needs PPOConfig.batched=True (RaceVecEnv's car restarts); the "
                         "per-copy adapter restarts a copy when all its agents have ended")
    if isinstance(env, str):
        factories = env_factories()
        if env not in factories:
            raise ValueError(f"env={env!r}; known: {sorted(factories)}")
        factory, kwargs = factories[env], dict(config.env_kwargs)
        fns = [lambda: factory(**kwargs) for _ in range(config.n_envs)]
    else:
        fns = [env for _ in range(config.n_envs)]
    if config.role is None:
        return ParallelEnvVecEnv(fns, reset_below=reset_below, spare_copies=spare_copies)
    from baselines.ppo.selfplay import make_opponent

    envs = [fn() for fn in fns]
    agents = role_agents(envs[0], config.role)
    policy = make_opponent(config.opponent if opponent is None else opponent, envs)
    return ParallelEnvVecEnv(
        envs, agents=agents, opponent_policy=policy, reset_below=reset_below, spare_copies=spare_copies
    )


@dataclasses.dataclass
class LearningCurve:
    """One record per finished episode of an env copy (all its agents ended).

    Keys: ``timesteps`` (SB3 slot-steps so far), ``agent_steps`` (live agent-steps so far),
    ``wall_s``, ``mean_distance`` (mean over agents of ``info["distance"]`` at their end; NaN if
    the env has no distance), ``mean_return``, ``env_steps`` (episode length), ``crashed`` (cars
    destroyed), ``laps`` (sum), ``max_clean_laps``; with the adapter's ``reset_below`` > 1 also
    ``cut_short`` (agents truncated by the early reset: their distance is that of a shorter episode).
    """

    records: list[dict] = dataclasses.field(default_factory=list)

    def column(self, key: str) -> np.ndarray:
        return np.array([r[key] for r in self.records], dtype=float)

    def save_csv(self, path: str | Path) -> None:
        if not self.records:
            raise ValueError("LearningCurve.save_csv: no episodes recorded")
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(self.records[0]))
            writer.writeheader()
            writer.writerows(self.records)

    def plot(self, path: str | Path, baseline: float | None = None, window: int = 10, title: str = "") -> None:
        """Mean distance per episode (predator-prey: share captured) against agent-steps (+ running mean) into a PNG."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        first = self.records[0] if self.records else {}
        column = "captured" if "captured" in first else "reached" if "reached" in first else "mean_distance"
        capture = column != "mean_distance"  # a share of episodes, not metres
        x, y = self.column("agent_steps"), self.column(column)
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(x, y, ".", alpha=0.35, label="episode" if capture else "episode (mean over cars)")
        if len(y) >= window:
            smooth = np.convolve(y, np.ones(window) / window, mode="valid")
            ax.plot(x[window - 1 :], smooth, "-", label=f"running mean of {window}")
        if baseline is not None:
            unit = f"{baseline:.2f}" if capture else f"{baseline:.0f} m"
            ax.axhline(baseline, color="grey", linestyle="--", label=f"random policy ({unit})")
        ax.set_xlabel("agent-steps (live)")
        ax.set_ylabel({"captured": "captured (share of the role's agents)", "reached": "reached the goal (share)",
                       "mean_distance": "distance per car per episode (m)"}[column])
        ax.set_title(title or f"PPO ({column})")
        ax.legend()
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)


class CurveCallback(BaseCallback):
    """Records the learning curve, counts live agent-steps, logs to SB3's logger, shows progress."""

    def __init__(self, curve: LearningCurve, total: int, progress_bar: bool):
        super().__init__()
        self.curve, self.total, self.show = curve, total, progress_bar
        self.agent_steps = 0
        self.t0 = time.perf_counter()
        self.bar = None

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()
        if self.show:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=self.total, unit="step", desc="PPO", dynamic_ncols=True)

    def _on_step(self) -> bool:
        mask = live_mask(self.training_env)
        self.agent_steps += int(mask.sum()) if mask is not None else self.training_env.num_envs
        for info in self.locals["infos"]:
            summary = info.get("env_episode")
            if summary is not None:
                self._record(summary)
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        return True

    def _record(self, summary: dict) -> None:
        finals = list(summary["agent_infos"].values())
        distance = [f["distance"] for f in finals if "distance" in f]
        record = {
            "timesteps": int(self.num_timesteps),
            "agent_steps": self.agent_steps,
            "wall_s": round(time.perf_counter() - self.t0, 3),
            "mean_distance": float(np.mean(distance)) if distance else float("nan"),
            "mean_return": summary["r"],
            "env_steps": summary["l"],
            "crashed": int(sum(bool(f.get("crashed", False)) for f in finals)),
            "laps": int(sum(f.get("lap", 0) for f in finals)),
            "max_clean_laps": int(max((f.get("clean_laps", 0) for f in finals), default=0)),
        }
        if "cut_short" in summary:  # ParallelEnvVecEnv(reset_below > 1): agents truncated early
            record["cut_short"] = int(summary["cut_short"])
        if finals and "captured" in finals[0]:  # predator_prey_v0: prey caught (or caught by us)
            record["captured"] = float(np.mean([bool(f["captured"]) for f in finals]))
            record["time_to_contact"] = float(np.mean([f["time_to_contact"] for f in finals]))
        if finals and "reached_goal" in finals[0]:  # rover_v0: in the zone by the correct route
            record["reached"] = float(np.mean([bool(f["reached_goal"] and f["correct_route"]) for f in finals]))
            record["route_progress"] = float(np.mean([f["progress"] for f in finals]))
        if finals and "reached_light" in finals[0]:  # phototaxis_v0
            record["reached"] = float(np.mean([bool(f["reached_light"]) for f in finals]))
        self.curve.records.append(record)
        self.logger.record_mean("robo_arena/mean_distance", record["mean_distance"])
        self.logger.record("robo_arena/agent_steps", self.agent_steps)
        if self.bar is not None:
            recent = self.curve.records[-10:]
            if "captured" in record:
                self.bar.set_postfix(
                    captured=f"{np.mean([r.get('captured', 0.0) for r in recent]):.2f}",
                    ret=f"{np.mean([r['mean_return'] for r in recent]):.2f}",
                )
                return
            self.bar.set_postfix(
                dist=f"{np.mean([r['mean_distance'] for r in recent]):.0f}m",
                ret=f"{np.mean([r['mean_return'] for r in recent]):.1f}",
                crashed=sum(r["crashed"] for r in self.curve.records),
            )

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


class StopAfterSeconds(BaseCallback):
    """Stops ``learn()`` after ``seconds`` of wall-clock training (for time-boxed benchmark runs)."""

    def __init__(self, seconds: float):
        super().__init__()
        self.seconds = seconds

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return time.perf_counter() - self.t0 < self.seconds


def _check_tensorboard(path: str | None) -> None:
    if path is None:
        return
    try:
        import tensorboard  # noqa: F401
    except ImportError as e:
        raise ImportError(
            f"tensorboard_log={path!r} needs the tensorboard package, which is not installed: "
            "pip install tensorboard (or leave tensorboard_log=None; the learning curve is still returned)"
        ) from e


def build_model(vec_env, config: PPOConfig) -> MaskedPPO:
    """A MaskedPPO with the config's hyper-parameters (sets torch's thread count)."""
    _check_tensorboard(config.tensorboard_log)
    torch.set_num_threads(config.torch_threads)
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[config.activation]
    return MaskedPPO(
        "MlpPolicy",
        vec_env,
        learning_rate=config.learning_rate,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        vf_coef=config.vf_coef,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs=dict(net_arch=dict(pi=list(config.net_arch), vf=list(config.net_arch)), activation_fn=activation),
        tensorboard_log=config.tensorboard_log,
        seed=config.seed,
        device=config.device,
        verbose=config.verbose,
    )


def train_ppo(
    env: str | Callable[[], Any] = "race_v0",
    config: PPOConfig | None = None,
    callback: BaseCallback | None = None,
    opponent: Any = None,
    reset_below: int = 1,
    spare_copies: int = 0,
    vec_env: Any = None,
    restart: str = "race",
) -> tuple[MaskedPPO, LearningCurve]:
    """Train PPO (shared parameters over all agents) and return ``(model, curve)``.

    ``env`` is a name (``"race_v0"``; ``config`` then defaults to ``PPO_DEFAULTS[env]``) or a
    zero-argument factory of a PettingZoo ParallelEnv. The training VecEnv is closed on return;
    the model keeps the config (``model.robo_arena_ppo``) for :func:`save`.

    Team envs (``config.role`` set, e.g. ``predator_prey_v0``): only the role's agents are PPO
    slots; ``opponent`` (default ``config.opponent``: ``"bbr"`` or a checkpoint path; or an SB3
    model/policy used frozen, or a callable) drives the other team.

    ``reset_below`` > 1 turns on the adapter's early reset (see :class:`ParallelEnvVecEnv`; off
    by default): a copy resets once fewer than ``reset_below`` of its agents are running.
    ``spare_copies`` > 0 turns on slot recycling (off by default): extra env copies start new
    episodes in the slots of agents that have ended, so fewer rows are waiting slots.
    ``restart="car"`` (``config.batched`` only; default ``"race"``) restarts each car in its
    slot as soon as it ends, so no row waits (see :class:`RaceVecEnv`).
    ``vec_env``: a VecEnv built by the caller to train on instead (e.g. a ``RaceVecEnv`` on the
    harness's monitored race batch); ``env`` then only names the environment for the defaults
    and the saved metadata, and ``opponent``, ``reset_below``, ``spare_copies`` and ``restart`` are unused.
    """
    if config is None:
        if not isinstance(env, str):
            raise ValueError("train_ppo: pass a PPOConfig when env is a factory (the defaults are per env name)")
        config = default_config(env)
    if vec_env is None:
        vec_env = make_vec_env(env, config, opponent, reset_below=reset_below, spare_copies=spare_copies,
                               restart=restart)
    curve = LearningCurve()
    try:
        model = build_model(vec_env, config)
        model.robo_arena_ppo = {"env_name": env if isinstance(env, str) else None, "config": config.to_dict()}
        if config.role is not None:
            model.robo_arena_ppo["opponent"] = config.opponent if opponent is None else describe_opponent(opponent)
        callbacks = [CurveCallback(curve, config.total_timesteps, config.progress_bar)]
        if callback is not None:
            callbacks.append(callback)
        model.learn(total_timesteps=config.total_timesteps, callback=callbacks, tb_log_name="ppo")
    finally:
        vec_env.close()
    return model, curve


def describe_opponent(opponent: Any) -> str:
    """A short JSON-safe label of an opponent (stored beside the config in a checkpoint)."""
    if isinstance(opponent, (str, Path)):
        return str(opponent)
    return f"frozen:{type(opponent).__name__}"


def save(model: MaskedPPO, path: str | Path) -> None:
    """SB3 zip; the run's config is stored as plain JSON so that :func:`load` needs no pickle."""
    include = ["robo_arena_ppo"] if hasattr(model, "robo_arena_ppo") else None
    model.save(path, include=include)


def read_saved_config(path: str | Path) -> tuple[str | None, PPOConfig]:
    """The (env_name, PPOConfig) stored by :func:`save`, read as plain JSON."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not an SB3 PPO checkpoint written by baselines.ppo.train.save ({e})") from e
    stored = data.get(CONFIG_KEY)
    if not isinstance(stored, dict) or "config" not in stored:
        raise ValueError(f"{path}: no {CONFIG_KEY!r} entry; only checkpoints written by baselines.ppo.train.save load")
    return stored.get("env_name"), PPOConfig.from_dict(stored["config"])


def load(path: str | Path, env: str | Callable[[], Any] | None = None) -> MaskedPPO:
    """Load a checkpoint written by :func:`save` without unpickling anything.

    ``env`` (a name or a factory) rebuilds the spaces; by default the stored env name and
    env_kwargs. The returned model has no env attached: ``model.predict(obs)`` works, and
    ``model.set_env(vec_env)`` continues training.
    """
    env_name, config = read_saved_config(path)
    env = env_name if env is None else env
    if env is None:
        raise ValueError(f"{path}: trained on a custom env factory; pass env=<the factory> to load()")
    probe = make_vec_env(env, config.replace(n_envs=1, batched=False), opponent=lambda observations: {})  # spaces only
    probe.close()
    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data").decode("utf-8"))
    rebuilt = {
        "policy_class": ActorCriticPolicy,
        "observation_space": probe.observation_space,
        "action_space": probe.action_space,
        "lr_schedule": ConstantSchedule(config.learning_rate),
        "learning_rate": config.learning_rate,
        "clip_range": ConstantSchedule(config.clip_range),
        "rollout_buffer_class": MaskedRolloutBuffer,
        "policy_kwargs": {
            "net_arch": dict(pi=list(config.net_arch), vf=list(config.net_arch)),
            "activation_fn": {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[config.activation],
        },
    }
    custom = {}
    for key, value in data.items():
        if isinstance(value, dict) and ":serialized:" in value or key in rebuilt:
            custom[key] = rebuilt.get(key)  # None for run-time state (last obs, ep buffers, ...)
    model = MaskedPPO.load(path, env=None, device=config.device, custom_objects=custom)
    model.robo_arena_ppo = data[CONFIG_KEY]
    return model


# -- command line -----------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.ppo.train",
        description="Train SB3 PPO (parameter sharing, dead-slot masking) on a robo_arena env. "
        "Unset options take the env's defaults from baselines.ppo.config.PPO_DEFAULTS.",
    )
    parser.add_argument("--env", default="race_v0", choices=sorted(env_factories()),
                        help="environment name (default: race_v0)")
    parser.add_argument("--env-kwargs", default="{}", help='JSON dict merged into env_kwargs, e.g. \'{"n_cars": 4}\'')
    parser.add_argument("--save", default=None, help="write the trained model to this .zip")
    parser.add_argument("--curve", default=None, help="write the learning curve to this .csv (and a .png beside it)")
    parser.add_argument("--restart", choices=("race", "car"), default="race",
                        help="with --batched: 'car' restarts each car in its slot as soon as it ends, so no slot "
                             "waits (ghost cars, lasers7); default 'race': a race restarts when all its cars have ended")
    docs = field_docs()
    for f in dataclasses.fields(PPOConfig):
        if f.name == "env_kwargs":
            continue
        flag = "--" + f.name.replace("_", "-")
        help_text = docs.get(f.name, "")
        if f.name == "net_arch":
            parser.add_argument(flag, type=integer, nargs="+", default=None, help=help_text)
        elif f.name in ("progress_bar", "batched"):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
        elif f.name in ("seed",):
            parser.add_argument(flag, type=lambda s: None if s.lower() == "none" else integer(s), default=None,
                                help=help_text)
        elif f.name in ("tensorboard_log", "role"):
            parser.add_argument(flag, type=str, default=None, help=help_text)
        else:
            kind = {"int": integer, "float": number(), "str": str}[str(f.type)]
            parser.add_argument(flag, type=kind, default=None, help=help_text)
    return parser


def checked_config(args: argparse.Namespace) -> PPOConfig:
    """The PPOConfig of parsed arguments, every argument checked before training (UserError):
    ``--env-kwargs`` a JSON dict the env accepts, each option within PPOConfig's ranges, the
    ``--batched`` / ``--restart`` / ``--role`` combination, ``--save`` (.zip) and ``--curve``
    (.csv) files that can be written."""
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as error:
        raise UserError(f"--env-kwargs {args.env_kwargs!r} is not JSON ({error}); allowed: a JSON dict, "
                        'e.g. \'{"n_cars": 4}\'') from None
    if not isinstance(env_kwargs, dict):
        raise UserError(f"--env-kwargs {args.env_kwargs!r} is a {type(env_kwargs).__name__}; allowed: a JSON dict")
    changes = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(PPOConfig)
        if f.name != "env_kwargs" and getattr(args, f.name, None) is not None
    }
    changes["env_kwargs"] = env_kwargs
    try:
        config = default_config(args.env).replace(**changes)
    except (ValueError, TypeError) as error:
        raise UserError(str(error)) from error
    if args.save:
        check_output_file(args.save, "--save", (".zip",))
    if args.curve:
        check_output_file(args.curve, "--curve", (".csv",))
    if args.restart != "race" and not config.batched:
        raise UserError(f"--restart {args.restart} needs --batched (RaceVecEnv's car restarts)")
    if config.batched and (args.env != "race_v0" or config.role is not None):
        raise UserError(f"--batched runs race_v0 copies as one batched race; got --env {args.env}"
                        + (f" --role {config.role}" if config.role is not None else ""))
    try:
        if config.batched:
            RaceVecEnv(config.env_kwargs, n_races=1, restart=args.restart).close()
        else:
            env = env_factories()[args.env](**config.env_kwargs)
            if config.role is not None:
                role_agents(env, config.role)
            env.close()
    except UserError:
        raise
    except (ValueError, TypeError) as error:
        raise UserError(f"--env {args.env} --env-kwargs {args.env_kwargs}: {error}") from error
    return config


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = checked_config(args)
    except UserError as error:
        parser.error(str(error))  # usage and one line, exit 2
    start = time.perf_counter()
    model, curve = train_ppo(args.env, config, restart=args.restart)
    minutes = (time.perf_counter() - start) / 60
    if curve.records and "captured" in curve.records[0]:
        last = curve.records[-20:]
        print(
            f"{len(curve.records)} episodes in {minutes:.1f} min; last {len(last)}: captured "
            f"{np.mean([r['captured'] for r in last]):.2f}, mean return {np.mean([r['mean_return'] for r in last]):.2f}"
        )
    elif curve.records:
        last = curve.records[-20:]
        print(
            f"{len(curve.records)} episodes in {minutes:.1f} min; last {len(last)}: mean distance "
            f"{np.mean([r['mean_distance'] for r in last]):.1f} m, mean return {np.mean([r['mean_return'] for r in last]):.2f}"
        )
    if args.save:
        save(model, args.save)
        print(f"saved {args.save}")
    if args.curve and curve.records:
        curve.save_csv(args.curve)
        curve.plot(Path(args.curve).with_suffix(".png"))
        print(f"wrote {args.curve} and {Path(args.curve).with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
