"""Draw the pictures of docs/tasks/hunt-v1.md and evade-v1.md: the task's BBR learner against
each opponent of the pool, on the first validation epoch of that opponent's block (the epochs
the evaluation plays), one panel per opponent with the paths and the epoch's seed 004 fitness.

    python docs/tasks/render_hunt_v1.py
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from robo_arena.bench.evaluation import EPOCH_BLOCK  # noqa: E402
from robo_arena.bench.tasks import get_task  # noqa: E402
from robo_arena.envs.predator_prey.fitness import avoidance_term  # noqa: E402
from robo_arena.envs.predator_prey.heuristic import PredatorBBR, PreyBBR, TeamPolicy  # noqa: E402
from robo_arena.envs.predator_prey.opponents import load_pool  # noqa: E402


def play(env, policy, seed: int, swap: bool):
    """One epoch: (paths (cycles + 1, n, 2), time to contact, Eq. 5 of the prey)."""
    observations, _ = env.reset(seed=seed, options={"swap_starts": swap})
    policy.reset()
    paths, avoidance, final = [env.state().reshape(-1, 4)[:, :2].copy()], 0.0, {}
    while env.agents:
        actions = policy({a: observations[a] for a in env.agents})
        observations, _, _, _, infos = env.step(actions)
        final.update(infos)
        if "prey_0" in actions:
            avoidance += avoidance_term(actions["prey_0"], observations["prey_0"][:8], env.config.max_cycles)
        paths.append(env.state().reshape(-1, 4)[:, :2].copy())
    return np.array(paths), final["prey_0"]["time_to_contact"], avoidance


def draw(task_id: str, out: str) -> None:
    task = get_task(task_id)
    role = task.extra["role"]
    pool = load_pool(task.evaluation["pool"], "prey" if role == "predator" else "predator")
    env = task.make_env()
    T = env.config.max_cycles
    fig, axes = plt.subplots(1, len(pool), figsize=(3.2 * len(pool), 3.4))
    for k, (entry, ax) in enumerate(zip(pool, np.atleast_1d(axes))):
        learner = PredatorBBR() if role == "predator" else PreyBBR()
        opponent = entry.make(env.config)
        policy = TeamPolicy(*((learner, opponent) if role == "predator" else (opponent, learner)))
        seed = task.evaluation["seed"] + EPOCH_BLOCK * k
        paths, tc, avoidance = play(env, policy, seed, swap=False)
        size = env.config.arena_size
        ax.add_patch(plt.Rectangle((0, 0), size, size, fill=False, lw=2))
        for box in env.sim.arena.box_corners():
            ax.add_patch(plt.Polygon(box, color="0.55"))
        for i, (colour, name) in enumerate((("tab:red", "predator"), ("tab:blue", "prey"))):
            ax.plot(paths[:, i, 0], paths[:, i, 1], color=colour, lw=1.2, label=name)
            ax.plot(*paths[0, i], "o", color=colour, ms=4)
            ax.plot(*paths[-1, i], "s", color=colour, ms=5)
        caught = f"caught at {tc}" if tc < T else "not caught"
        score = f"f_pred = {1 - tc / T:.2f}" if role == "predator" else f"Eq. 5 = {avoidance:.2f}"
        ax.set_title(f"vs {entry.name}\n{caught}, {score}", fontsize=9)
        ax.set_xlim(-0.02, size + 0.02)
        ax.set_ylim(-0.02, size + 0.02)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    np.atleast_1d(axes)[0].legend(loc="upper center", fontsize=7)
    fig.suptitle(f"{task_id}: the BBR {role} against pool {task.evaluation['pool']} "
                 f"(first validation epoch of each opponent's block; o start, square end)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    env.close()


if __name__ == "__main__":
    draw("hunt-v1", "docs/tasks/hunt-v1.png")
    draw("evade-v1", "docs/tasks/evade-v1.png")
