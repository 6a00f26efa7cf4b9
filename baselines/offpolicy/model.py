"""Build, save and load the off-policy models; loading never unpickles.

``save(model, path)`` writes SB3's zip and stores beside SB3's own entries the run's
:class:`~baselines.offpolicy.config.OffPolicyConfig` and the race_v0 arguments as plain JSON.
``load(path)`` reads only that JSON and the weights: it rebuilds the model from the stored
configuration (the spaces from a race_v0 made with the stored arguments) and loads the
networks and optimisers with SB3's ``set_parameters`` and the entropy coefficient from
``pytorch_variables.pth``, both read with ``torch.load(weights_only=True)``. SB3's cloudpickled
entries of the zip (spaces, schedules, classes) are never read.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import VecEnv

from baselines.offpolicy.config import OffPolicyConfig
from baselines.offpolicy.masked import MASKED, FlatDiscreteVecEnv

CHECKPOINT_KEY = "robo_arena_offpolicy"  # the zip's data entry: {"config", "env_kwargs", "budget"} as plain JSON


def wrap_for(config: OffPolicyConfig, vec_env: VecEnv) -> VecEnv:
    """The VecEnv the algorithm trains on: DQN sees race_v0's 3 x 3 actions as Discrete(9)."""
    return FlatDiscreteVecEnv(vec_env) if config.algorithm == "dqn" else vec_env


def build_model(config: OffPolicyConfig, vec_env: VecEnv, seed: int | None, budget: int):
    """The masked SB3 algorithm of ``config`` on ``vec_env`` (already wrapped by :func:`wrap_for`)
    for a run of ``budget`` slot-steps, seeded with ``seed`` (torch, numpy, random, the action
    space and the VecEnv)."""
    torch.set_num_threads(config.torch_threads)
    noise = None
    if config.action_noise_sigma is not None:
        dim = vec_env.action_space.shape[0]
        noise = NormalActionNoise(mean=np.zeros(dim), sigma=config.action_noise_sigma * np.ones(dim))
    extra = {"action_noise": noise} if config.algorithm == "td3" else {}
    return MASKED[config.algorithm]("MlpPolicy", vec_env, policy_kwargs=dict(net_arch=list(config.net_arch)),
                                    seed=seed, device=config.device, verbose=0, **config.sb3_kwargs(budget), **extra)


def save(model, path: str | Path) -> None:
    """SB3's zip, with the run's configuration as plain JSON (``model.robo_arena_offpolicy``)."""
    if not hasattr(model, CHECKPOINT_KEY):
        raise ValueError("save: the model has no robo_arena_offpolicy entry; save models the off-policy "
                         "harness methods trained (baselines.offpolicy.harness)")
    model.save(path, include=[CHECKPOINT_KEY])


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The JSON entry :func:`save` stored: ``{"config": ..., "env_kwargs": ..., "budget": ...}``."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
    except (OSError, zipfile.BadZipFile, KeyError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not an SB3 checkpoint written by baselines.offpolicy.model.save ({error})") from error
    stored = data.get(CHECKPOINT_KEY)
    if not isinstance(stored, dict) or not {"config", "env_kwargs", "budget"} <= set(stored):
        raise ValueError(f"{path}: no {CHECKPOINT_KEY!r} entry; only checkpoints written by "
                         "baselines.offpolicy.model.save load")
    return stored


def load(path: str | Path):
    """The model :func:`save` wrote, rebuilt without unpickling (no env attached:
    ``model.predict(obs)`` works; ``model.set_env(venv)`` continues training)."""
    from baselines.ppo.vec_env import ParallelEnvVecEnv
    from robo_arena import race_v0

    stored = read_checkpoint(path)
    config = OffPolicyConfig.from_dict(stored["config"])
    probe = wrap_for(config, ParallelEnvVecEnv(race_v0.parallel_env(**{**stored["env_kwargs"], "n_cars": 1})))
    model = build_model(config.replace(hyperparameters={**config.hyperparameters, "buffer_size": 1}), probe, None,
                        stored["budget"])
    probe.close()
    model.set_parameters(str(path), exact_match=True, device=config.device)
    _, _, variables = load_from_zip_file(path, device=config.device, load_data=False)
    for name, value in (variables or {}).items():  # SAC's log_ent_coef
        getattr(model, name).data.copy_(value.data)
    model.env = None
    model.robo_arena_offpolicy = stored
    return model
