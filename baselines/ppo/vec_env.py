"""A PettingZoo ParallelEnv as a Stable-Baselines3 VecEnv, one slot per agent (parameter sharing).

Why not SuperSuit: with today's versions (pettingzoo 1.27, SB3 2.9, SuperSuit 3.11) its route
``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` breaks ``PPO(seed=...)`` (no ``seed``
on ``ConcatVecEnv``), ``black_death_v3`` reports an agent's end one step late (it tests
``terminations & truncations``), ``TimeLimit.truncated`` is never set (so PPO does not bootstrap
at time limits) and ``num_cpus >= 2`` hangs at exit without ``close()``. Wrapping each fault
would still leave black death's fabricated transitions (zero observations, zero rewards) in
PPO's batches. This adapter is one small class whose semantics are tested
(``tests/test_ppo.py``).

Slots
-----
Every copy ``c`` of the environment contributes one slot per controlled agent, in the order
of ``agents``: slot ``c * len(agents) + j`` is agent ``agents[j]`` of copy ``c``. One policy
acts for all slots, so agents of the same role share parameters.

Agents that end at different times
----------------------------------
When an agent terminates or truncates, its slot reports ``done=True`` that step with
``info["terminal_observation"]`` (the agent's last observation), and
``info["TimeLimit.truncated"] = True`` when it was truncated and not terminated, so SB3
bootstraps from the terminal observation's value at time limits and not at crashes. The info
also carries ``info["episode"] = {"r", "l", "t"}`` (Monitor style: return, length, seconds)
plus the env's own final info for the agent.

From then on the slot is *dead* until every controlled agent of its copy has ended: the
adapter sends **no action** for that agent to the environment. Each step the dead slot
returns a zero observation, reward 0, ``done=True`` and ``info["dead_slot"] = True``, and
``step_live[slot]`` is False. These are not transitions of the environment, so they must not
reach the learner: :class:`baselines.ppo.masked.MaskedPPO` reads ``step_live`` after every step
and drops those rows from its rollout batches (the ``done=True`` on every dead step also cuts
them out of GAE, so they never leak into a real transition's advantage). With plain SB3 PPO the
dead rows would be trained on (advantage ``-V(0)``); use ``MaskedPPO``.

When all controlled agents of a copy have ended, the copy resets at once (as SB3's
``DummyVecEnv`` does): the slots of that step return the new episode's first observations,
and the first slot of the copy gets ``info["env_episode"]`` with a summary of the episode
(``r``: mean return over agents, ``l``: env steps, ``agent_infos``: each agent's final info).
Agents not in ``agents`` (an opponent team) are driven by ``opponent_policy``.

Early reset (``reset_below``, off by default)
---------------------------------------------
``reset_below=k`` (1 <= k <= len(agents); default 1 = the behaviour above) resets a copy as
soon as fewer than ``k`` of its controlled agents are still running, to spend fewer steps on
waiting slots. The agents still running at that step are *truncated*, not terminated: their
slots report ``done=True`` with ``info["terminal_observation"]``, ``info["TimeLimit.truncated"]
= True`` (SB3 bootstraps from the value of that observation, as at a time limit) and
``info["cut_short"] = True``; their final infos in ``env_episode["agent_infos"]`` carry
``cut_short=True`` and ``terminated=False``, and ``env_episode["cut_short"]`` counts them. The
price: those agents' episodes are shorter than the environment's (distance, laps and returns
per episode are those of the cut episode), so a learning curve trained this way is not the
race that is evaluated; use it for throughput, not for figures compared with the default.

Slot recycling (``spare_copies``, off by default)
-------------------------------------------------
``spare_copies=m`` adds ``m`` env copies (made with the first factory) that hold no slots at
first. An agent that ends frees its slot at once (it then waits as a dead slot, masked as
above); after each step, while ``len(agents)`` slots are free and a copy is idle, the lowest idle
copy resets and its agents take the lowest free slots (``agents`` order). Each episode runs to
its own end, nothing is truncated or fabricated: a slot's rows are one agent's transitions up
to its ``done=True``, then another episode's (the same hand-over as an automatic reset), so
MaskedPPO's masks, GAE cuts and bootstrapping are as before; ``env_episode`` comes on the slot
of the copy's first agent that ended in its last step. The slot -> (copy, agent) map then
changes over time (``get_attr``/``env_method`` reach the copy holding the slot). Not
supported with an opponent team (``opponent_policy``).

Per-step cost
-------------
Each step the adapter builds one action dict per copy (``zip`` over the running agents), then
writes the copy's observations, rewards and episode counters with one numpy call each; the
env's per-agent info dicts are passed on without copying, except for an agent that ends (its
info is copied before ``episode``/``terminal_observation`` are added).

Seeding and shutdown
--------------------
``seed(s)`` makes the next ``reset()`` reset copy ``c`` with seed ``s + c`` (PPO(seed=s) calls
it); later automatic resets pass ``seed=None`` so each copy's own generator continues, which
keeps a seeded run reproducible. ``close()`` closes every copy; it is idempotent, and the
adapter runs in-process, so there is nothing to hang at exit.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

EnvOrFactory = Any  # a pettingzoo.ParallelEnv, or a zero-argument callable returning one


class ParallelEnvVecEnv(VecEnv):
    """SB3 VecEnv over copies of a PettingZoo ParallelEnv: one slot per (copy, agent).

    :param envs: a ParallelEnv, or a sequence of ParallelEnvs or of zero-argument factories.
    :param agents: the controlled agents (one role, equal spaces); default all ``possible_agents``.
    :param opponent_policy: for the other agents: ``{agent: obs} -> {agent: action}``.
    :param reset_below: reset a copy once fewer than this many of its controlled agents run
        (the rest truncated, ``info["cut_short"]``); default 1: only when all have ended.
    :param spare_copies: extra env copies (made with the first factory) that start new episodes
        in the slots of agents that have ended (slot recycling); default 0: off.
    """

    def __init__(
        self,
        envs: EnvOrFactory | Sequence[EnvOrFactory],
        agents: Sequence[str] | None = None,
        opponent_policy: Callable[[dict], dict] | None = None,
        reset_below: int = 1,
        spare_copies: int = 0,
    ):
        if hasattr(envs, "possible_agents") or not isinstance(envs, Sequence):
            envs = [envs]
        if len(envs) == 0:
            raise ValueError("ParallelEnvVecEnv: envs is empty; pass at least one env or factory")
        if not isinstance(spare_copies, (int, np.integer)) or isinstance(spare_copies, bool) or spare_copies < 0:
            raise ValueError(f"ParallelEnvVecEnv: spare_copies={spare_copies!r}; must be an integer >= 0")
        if spare_copies and hasattr(envs[0], "possible_agents"):
            raise ValueError("ParallelEnvVecEnv: spare_copies needs env factories (zero-argument callables), not envs")
        self.n_groups = len(envs)  # slot groups: slots = n_groups x agents
        self.envs = [e if hasattr(e, "possible_agents") else e() for e in envs]
        self.envs += [envs[0]() for _ in range(spare_copies)]
        self.spare_copies = int(spare_copies)
        first = self.envs[0]
        self.agents = list(first.possible_agents if agents is None else agents)
        if not self.agents:
            raise ValueError("ParallelEnvVecEnv: no agents to control")
        for env in self.envs:
            missing = [a for a in self.agents if a not in env.possible_agents]
            if missing:
                raise ValueError(f"ParallelEnvVecEnv: agents {missing} are not in possible_agents {env.possible_agents}")
        self.others = [a for a in first.possible_agents if a not in self.agents]
        if self.others and opponent_policy is None:
            raise ValueError(
                f"ParallelEnvVecEnv: agents {self.others} are not controlled; pass opponent_policy to drive them"
            )
        if self.others and spare_copies:
            raise ValueError(
                "ParallelEnvVecEnv: spare_copies is not supported with an opponent team (opponents such as "
                "PerCopyOpponent expect one call per slot group in copy order)"
            )
        self.opponent_policy = opponent_policy
        obs_space = first.observation_space(self.agents[0])
        act_space = first.action_space(self.agents[0])
        bad = [
            a for env in self.envs for a in self.agents
            if env.observation_space(a) != obs_space or env.action_space(a) != act_space
        ]
        if bad:
            raise ValueError(
                f"ParallelEnvVecEnv: agents {sorted(set(bad))} have other spaces than {self.agents[0]!r}; "
                "parameter sharing needs one observation and one action space (control one role)"
            )
        self.n_agents = len(self.agents)
        self._agent_index = {a: j for j, a in enumerate(self.agents)}
        self.n_copies = len(self.envs)
        if not isinstance(reset_below, (int, np.integer)) or isinstance(reset_below, bool) or not (
            1 <= reset_below <= self.n_agents
        ):
            raise ValueError(
                f"ParallelEnvVecEnv: reset_below={reset_below!r}; must be an integer in [1, {self.n_agents}] "
                "(1: reset a copy only when all its controlled agents have ended)"
            )
        self.reset_below = int(reset_below)
        num_envs = self.n_groups * self.n_agents
        super().__init__(num_envs, obs_space, act_space)
        self._obs = np.zeros((num_envs, *obs_space.shape), dtype=obs_space.dtype)
        self.live = np.zeros(num_envs, dtype=bool)  # slot has an agent that acts next step
        self.step_live = np.ones(num_envs, dtype=bool)  # slot's last transition was real
        self._ep_return = np.zeros(num_envs)
        self._ep_len = np.zeros(num_envs, dtype=np.int64)
        self._copy_steps = np.zeros(self.n_copies, dtype=np.int64)
        self._copy_t0 = np.zeros(self.n_copies)
        self._final: list[dict] = [{} for _ in range(self.n_copies)]
        self._other_obs: list[dict] = [{} for _ in range(self.n_copies)]
        self._copy_seeds: list[int | None] = [None] * self.n_copies
        self._actions: np.ndarray | None = None
        # Per copy: the controlled agents still running and their slots (a slice while all run).
        self._running: list[list[str]] = [[] for _ in range(self.n_copies)]
        self._running_slots: list[slice | np.ndarray] = [slice(0, 0)] * self.n_copies
        self._slot_of: list[dict[str, int]] = [{} for _ in range(self.n_copies)]  # agent -> slot, per copy
        self._slot_copy = np.full(num_envs, -1, dtype=np.intp)  # the copy that holds each slot (-1: free)
        self._active = np.zeros(self.n_copies, dtype=bool)  # copy is in an episode (holds slots)
        self.closed = False

    # -- seeding and resets -------------------------------------------------------------

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed copy ``c`` with ``seed + c`` at the next ``reset()``; returns the per-slot seeds."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._copy_seeds = [seed + c for c in range(self.n_copies)]
        self._seeds = [self._copy_seeds[s // self.n_agents] for s in range(self.num_envs)]
        return self._seeds

    def reset(self) -> np.ndarray:
        n = self.n_agents
        self._active[:] = False
        self._slot_copy[:] = -1
        self.live[:] = False
        for c in range(self.n_groups):  # copy c starts in slot group c; spare copies wait
            self._reset_copy(c, list(range(c * n, (c + 1) * n)))
        self._reset_seeds()
        self._reset_options()
        self.step_live = self.live.copy()
        return self._obs.copy()

    def _reset_copy(self, c: int, slots: list[int]) -> None:
        """Start a new episode of copy ``c`` whose agents take ``slots`` (in the order of ``agents``)."""
        seed, self._copy_seeds[c] = self._copy_seeds[c], None
        options = self._options[slots[0]] or None
        obs, infos = self.envs[c].reset(seed=seed, options=options)
        self._slot_of[c] = dict(zip(self.agents, slots))
        for agent, s in zip(self.agents, slots):
            present = agent in obs
            self.live[s] = present
            self._obs[s] = obs[agent] if present else 0
            self.reset_infos[s] = dict(infos.get(agent, {}))
        self._slot_copy[slots] = c
        if self.spare_copies:  # with recycling a slot is held only while its agent runs
            self._slot_copy[[s for agent, s in zip(self.agents, slots) if agent not in obs]] = -1
        self._ep_return[slots] = 0.0
        self._ep_len[slots] = 0
        self._active[c] = True
        self._copy_steps[c] = 0
        self._copy_t0[c] = time.perf_counter()
        self._final[c] = {}
        self._other_obs[c] = {a: obs[a] for a in self.others if a in obs}
        self._set_running(c, [a for a in self.agents if a in obs])

    def _set_running(self, c: int, running: list[str]) -> None:
        slot_of = self._slot_of[c]
        slots = [slot_of[a] for a in running]
        self._running[c] = running
        if slots and slots == list(range(slots[0], slots[0] + len(slots))):
            self._running_slots[c] = slice(slots[0], slots[0] + len(slots))
        else:
            self._running_slots[c] = np.array(slots, dtype=np.intp)

    def _start_spare_copies(self) -> None:
        """Slot recycling: while enough slots are free, an idle copy starts an episode in them."""
        n = self.n_agents
        free = np.flatnonzero(self._slot_copy < 0)
        while len(free) >= n:
            idle = np.flatnonzero(~self._active)
            if len(idle) == 0:
                return
            self._reset_copy(int(idle[0]), free[:n].tolist())
            free = free[n:]

    # -- stepping -----------------------------------------------------------------------

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("ParallelEnvVecEnv: step_wait() without step_async()")
        actions, self._actions = self._actions, None
        step_live = self.live.copy()
        self.step_live = step_live
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = ~step_live  # waiting slots report done=True every step
        infos: list[dict] = [{} if live else {"dead_slot": True} for live in step_live.tolist()]
        recycle = self.spare_copies > 0
        for c in np.flatnonzero(self._active).tolist():
            env = self.envs[c]
            running, slots = self._running[c], self._running_slots[c]
            act = dict(zip(running, actions[slots]))
            if self.others:
                alive = {a: o for a, o in self._other_obs[c].items() if a in env.agents}
                if alive:
                    act.update(self.opponent_policy(alive))
            obs, rew, term, trunc, info = env.step(act)
            self._copy_steps[c] += 1
            if self.others:
                self._other_obs[c] = {a: obs[a] for a in self.others if a in obs}
            slot_of = self._slot_of[c]
            ended = []
            if running:
                try:
                    rows = [obs[a] for a in running]
                except KeyError as e:
                    raise RuntimeError(
                        f"ParallelEnvVecEnv: agent {e.args[0]!r} was alive but the env returned no observation "
                        "for it; an agent must end through terminations or truncations"
                    ) from None
                # One numpy call per array for all running agents of the copy.
                r = np.array([rew[a] for a in running], dtype=np.float64)
                self._obs[slots] = rows
                rewards[slots] = r
                self._ep_return[slots] += r
                self._ep_len[slots] += 1
                for a in running:
                    # The env's info dict is passed on as is (not copied) unless the agent ends.
                    infos[slot_of[a]] = info.get(a, {})
                    if term[a] or trunc[a]:
                        ended.append(a)
                for a in ended:
                    self._end_agent(c, a, bool(term[a]), bool(trunc[a]), obs[a], infos, dones, cut=False)
                if ended:
                    running = [a for a in running if a not in ended]
                if running and len(running) < self.reset_below:
                    for a in running:  # reset_below: the copy's last agents are truncated, not terminated
                        self._end_agent(c, a, False, True, obs[a], infos, dones, cut=True)
                    ended += running
                    running = []
            if ended and running:
                self._set_running(c, running)
            if not running:  # every controlled agent of the copy has ended: reset it now
                finals = self._final[c]
                summary = {
                    "r": float(np.mean([f["episode"]["r"] for f in finals.values()])),
                    "l": int(self._copy_steps[c]),
                    "agent_infos": finals,
                }
                if self.reset_below > 1:
                    summary["cut_short"] = sum(bool(f.get("cut_short")) for f in finals.values())
                slots_c = [slot_of[a] for a in self.agents]
                self._active[c] = False
                if recycle:  # on the slot of the copy's first agent that ended this step
                    infos[slot_of[ended[0]] if ended else slots_c[0]]["env_episode"] = summary
                else:  # the copy restarts at once in its own slots
                    infos[slots_c[0]]["env_episode"] = summary
                    self._reset_copy(c, slots_c)
        if recycle:
            self._start_spare_copies()
        return self._obs.copy(), rewards, dones, infos

    def _end_agent(self, c, agent, terminated, truncated, last_obs, infos, dones, cut) -> None:
        """Slot book-keeping for an agent whose episode ends this step (``cut``: by reset_below)."""
        s = self._slot_of[c][agent]
        dones[s] = True
        self.live[s] = False
        if self.spare_copies:  # the slot is free for another copy's episode
            self._slot_copy[s] = -1
        episode = {
            "r": float(self._ep_return[s]),
            "l": int(self._ep_len[s]),
            "t": time.perf_counter() - self._copy_t0[c],
        }
        agent_info = dict(infos[s])
        final = dict(agent_info, episode=episode, terminated=terminated)
        if cut:
            final["cut_short"] = agent_info["cut_short"] = True
        self._final[c][agent] = final
        agent_info["episode"] = episode
        agent_info["terminal_observation"] = np.asarray(last_obs).copy()
        agent_info["TimeLimit.truncated"] = truncated and not terminated
        infos[s] = agent_info
        self._obs[s] = 0

    # -- the rest of the VecEnv interface ------------------------------------------------

    def close(self) -> None:
        if self.closed:
            return
        for env in self.envs:
            env.close()
        self.closed = True

    def __enter__(self) -> "ParallelEnvVecEnv":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _copy_of(self, slot: int) -> int:
        """The env copy that holds a slot (its slot group's copy while the slot is free)."""
        slot_copy = getattr(self, "_slot_copy", None)  # VecEnv.__init__ asks for render_mode early
        held = -1 if slot_copy is None else int(slot_copy[slot])
        return held if held >= 0 else slot // getattr(self, "n_agents", 1)

    def _copies(self, indices) -> list[int]:
        """Slot indices -> the distinct env copies that hold them (in order)."""
        slots = self._get_indices(indices)
        return list(dict.fromkeys(self._copy_of(s) for s in slots))

    def _get_indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(getattr(self, "num_envs", len(self.envs))))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """One value per requested slot (slots of one copy share the copy's attribute)."""
        return [getattr(self.envs[self._copy_of(s)], attr_name) for s in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for c in self._copies(indices):
            setattr(self.envs[c], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """Calls the method once per env copy holding the requested slots."""
        return [getattr(self.envs[c], method_name)(*method_args, **method_kwargs) for c in self._copies(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> list[np.ndarray | None]:
        return [env.render() for env in self.envs]
