"""Watchers of a training run: a progress bar and TensorBoard scalars.

A watcher is a callable of the monitor's :class:`~robo_arena.bench.monitor.CostRecord`, which
:meth:`LearningCostMonitor.watch <robo_arena.bench.monitor.LearningCostMonitor.watch>` calls at
each curve sample, after each evaluation and when training stops. Watchers only read the record,
so a run's result is the same with or without them.

* :class:`ProgressBar`: a tqdm bar of the agent-steps spent against the budget, with the cost so
  far and the best success measure; tqdm leaves it off when stderr is not a terminal.
* :class:`TensorBoardScalars`: ``agent_steps``-indexed scalars (``cost``, ``best_progress``,
  ``episodes``, ``env_steps``, and each evaluation's ``evaluation_score``) written with torch's
  ``SummaryWriter``, one folder per run (``DIR/<task>/<method>/seed<k>``). It needs the
  ``tensorboard`` package (the ``tensorboard`` extra) and torch (the ``rl`` extra):
  :func:`check_tensorboard` says so before any run starts.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from robo_arena.errors import UserError

TENSORBOARD_INSTALL = "pip install 'robo-arena[tensorboard]' (in a clone: pip install -e '.[tensorboard]')"
TORCH_INSTALL = "pip install torch==2.13.0 (the CPU build) or the rl extra"


class ProgressBar:
    """A tqdm bar of one run: agent-steps against ``budget``, cost and best progress so far."""

    def __init__(self, budget: int, label: str, enabled: bool | None = None, file=None):
        """``enabled``: None (default) shows the bar only when ``file`` (default stderr) is a
        terminal; True always, False never."""
        from tqdm.auto import tqdm

        self.bar = tqdm(total=budget, desc=label, unit="agent-step", unit_scale=True, leave=False, file=file,
                        disable=None if enabled is None else not enabled)  # None: tqdm asks isatty()

    def __call__(self, record) -> None:
        self.bar.update(min(record.agent_steps, self.bar.total) - self.bar.n)
        self.bar.set_postfix_str(f"cost {record.cost}, best {record.best_progress:.2f}", refresh=False)
        if record.stop_reason is not None:
            self.close()

    def close(self) -> None:
        self.bar.close()


def check_tensorboard(directory, option: str = "--tensorboard") -> Path:
    """``directory`` as a Path, if TensorBoard logging can be done: UserError naming what to
    install otherwise (before any run starts)."""
    missing = []
    if importlib.util.find_spec("tensorboard") is None:
        missing.append(f"the tensorboard package ({TENSORBOARD_INSTALL})")
    if importlib.util.find_spec("torch") is None:
        missing.append(f"torch, whose SummaryWriter writes the logs ({TORCH_INSTALL})")
    if missing:
        raise UserError(f"{option} {directory}: logging to TensorBoard needs {' and '.join(missing)}")
    path = Path(directory)
    if path.exists() and not path.is_dir():
        raise UserError(f"{option} {directory}: is a file; allowed: a directory (existing or new)")
    return path


def run_log_dir(directory, task_id: str, method: str, seed: int) -> Path:
    """The folder of one run's TensorBoard events under ``directory``."""
    return Path(directory) / task_id / method / f"seed{seed}"


class TensorBoardScalars:
    """Writes one run's scalars to ``log_dir`` with torch's ``SummaryWriter``."""

    def __init__(self, log_dir: str | os.PathLike):
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(log_dir=str(log_dir))
        self.evaluations_seen = 0
        self.closed = False

    def __call__(self, record) -> None:
        if self.closed:
            return
        step = int(record.agent_steps)
        for name in ("cost", "best_progress", "episodes", "env_steps"):
            self.writer.add_scalar(name, float(getattr(record, name)), step)
        for _, at_steps, _, score in record.evaluations[self.evaluations_seen:]:
            self.writer.add_scalar("evaluation_score", float(score), int(at_steps))
        self.evaluations_seen = len(record.evaluations)
        if record.stop_reason is not None:
            self.close()

    def close(self) -> None:
        if not self.closed:
            self.writer.close()
            self.closed = True
