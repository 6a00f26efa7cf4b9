"""The ``robo-arena`` command line.

Sub-commands so far:

* ``robo-arena list`` — the environments, tasks and methods that are registered, and the tasks
  each method fits.
* ``robo-arena play ENV`` — play any environment with its hand-coded (BBR) or a random
  controller and save a GIF or MP4 (``--set NAME=VALUE`` passes environment arguments).
* ``robo-arena train`` — train one method on one task with one seed; print what it cost.
* ``robo-arena bench`` — run a grid of methods x tasks x seeds into a results directory.
* ``robo-arena calibrate TASK`` — the task's calibration record (random, BBR and a learning
  reference's score and cost, the BBR's difficulty curve) and its plot, under
  ``results/calibration/``; a task no reference reaches is "unproven" in ``list``.
* ``robo-arena report DIR`` — build the Markdown report (table, box plots, curves) of a
  results directory; given a directory of grids (``results/``, whose ``published/`` folder holds
  the committed grids and studies) it rebuilds each grid's report and the results page
  ``docs/results.md`` (``--page``) with the papers' findings.

Status lines go through :mod:`logging` to stderr (``-v``: debug lines too, ``-q``: warnings and
errors only); what a command produces (the list, a run's record, a report) is printed to stdout.
``train`` and ``bench`` show a progress bar of the running run (agent-steps against the budget,
cost so far) on a terminal, off with ``-q``; ``--tensorboard DIR`` logs each run's scalars there.

Every argument is checked before any compute starts (:mod:`robo_arena.sim.validation`: numbers,
output paths and whether they can be written, task and method names, environment arguments).
A user error (:class:`~robo_arena.errors.UserError`) prints one line ``robo-arena: error: ...``
and exits with status 2; ``--debug`` shows its full traceback and cause instead. Any other
exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import time
from pathlib import Path

import numpy as np

from robo_arena.sim.validation import check_output_dir, check_output_file, number, whole_number
from robo_arena.errors import UserError

# environment -> (module, play's default arguments); the BBR of each: robo_arena.envs.heuristics
PLAYABLE = {
    "race_v0": ("robo_arena.race_v0", dict(n_cars=4, max_laps=2, max_steps=3000)),
    "predator_prey_v0": ("robo_arena.predator_prey_v0", dict(n_predators=1, n_prey=1)),
    "rover_v0": ("robo_arena.rover_v0", dict(n_rovers=1)),
    "phototaxis_v0": ("robo_arena.phototaxis_v0", dict(n_robots=1)),
}
ENVIRONMENTS = tuple(PLAYABLE)
CONTROLLERS = ("bbr", "random")

log = logging.getLogger("robo_arena.cli")


@contextlib.contextmanager
def _logging(verbosity: int):
    """For one command: the project's loggers (robo_arena, baselines) print to stderr at INFO,
    DEBUG with ``-v``, WARNING with ``-q`` (other libraries' stay as they are); their previous
    level and handlers come back afterwards, so calling :func:`main` from Python leaves the
    caller's logging configuration alone."""
    level = {-1: logging.WARNING, 0: logging.INFO}.get(verbosity, logging.DEBUG)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s" if verbosity <= 0 else "%(levelname)s %(name)s: %(message)s"))
    loggers = [logging.getLogger(name) for name in ("robo_arena", "baselines")]
    saved = [(logger.level, logger.handlers[:]) for logger in loggers]
    for logger in loggers:
        logger.handlers = [handler]
        logger.setLevel(level)
    try:
        yield
    finally:
        for logger, (old_level, old_handlers) in zip(loggers, saved):
            logger.setLevel(old_level)
            logger.handlers = old_handlers


def _argument(text: str) -> tuple[str, object]:
    """``name=value`` of ``--set``: the value as a Python literal (``4``, ``True``, ``"oval"``,
    ``(0.1, 0.2)``), or else as a plain string (``track=oval``)."""
    import ast

    name, equals, value = text.partition("=")
    if not equals or not name.isidentifier():
        raise argparse.ArgumentTypeError(f"--set takes NAME=VALUE (e.g. n_cars=2), got {text!r}")
    try:
        return name, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return name, value


@contextlib.contextmanager
def _as_user_error(prefix: str):
    """Turn the ValueError / TypeError of an argument check into a UserError starting with ``prefix``."""
    try:
        yield
    except UserError:
        raise
    except (ValueError, TypeError) as error:
        raise UserError(f"{prefix}{error}") from error


def _make_env(args):
    import importlib

    module, defaults = PLAYABLE[args.env]
    kwargs = {**defaults, **dict(args.set)}
    with _as_user_error(f"{args.env} with --set {kwargs}: " if args.set else f"{args.env}: "):
        return importlib.import_module(module).parallel_env(**kwargs, render_mode="rgb_array")


def _controller(name: str, env_name: str, env):
    if name == "bbr":
        from robo_arena.envs.heuristics import heuristic_for_env

        return heuristic_for_env(env_name, env)
    rng = np.random.default_rng(0)
    for agent in env.possible_agents:
        env.action_space(agent).seed(int(rng.integers(2**31)))
    return lambda observations: {agent: env.action_space(agent).sample() for agent in observations}


def _outcome(info: dict) -> str:
    """One agent's final info, its scalar entries only."""
    shown = []
    for key, value in info.items():
        if isinstance(value, float):
            shown.append(f"{key}={value:.2f}")
        elif isinstance(value, (bool, int, str)) or value is None:
            shown.append(f"{key}={value}")
    return ", ".join(shown)


def play(args) -> int:
    import imageio.v2 as imageio

    out = check_output_file(args.out, "--out", (".gif", ".mp4"))
    env = _make_env(args)
    controller = _controller(args.controller, args.env, env)
    observations, infos = env.reset(seed=args.seed)
    if hasattr(controller, "reset"):
        controller.reset()
    final = dict(infos)
    frames = [env.render()]
    step = 0
    started = time.perf_counter()
    while env.agents and step < args.steps:
        actions = controller({agent: observations[agent] for agent in env.agents})
        observations, rewards, terminations, truncations, infos = env.step(actions)
        final.update(infos)
        step += 1
        if step % args.frame_every == 0:
            frames.append(env.render())
        if step % 200 == 0:
            log.info("  step %5d: %d agents active", step, len(env.agents))
    frames.append(env.render())
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = max(1, round(env.metadata["render_fps"] / args.frame_every))
    if out.suffix.lower() == ".gif":
        imageio.mimsave(out, frames, duration=1000 / fps, loop=0)
    else:
        imageio.mimsave(out, frames, fps=fps)
    print(f"{args.env} with {args.controller}: {step} steps in {time.perf_counter() - started:.1f} s")
    for agent in env.possible_agents:
        print(f"  {agent}: {_outcome(final.get(agent, {}))}")
    log.info("wrote %s (%d frames)", out, len(frames))
    return 0


def list_environments(args) -> int:
    import pettingzoo

    import robo_arena  # noqa: F401  (registers)
    from robo_arena.bench.registry import method_entries
    from robo_arena.bench.tasks import TASKS

    print("environments:")
    for env_id in sorted(pettingzoo.parallel_registry):
        if env_id.startswith("robo_arena/"):
            print(f"  {env_id}")
    from robo_arena.bench.calibration import calibration_status

    print("tasks (calibration: see docs/tasks/calibration.md):")
    for task in TASKS.values():
        status = calibration_status(task)
        print(f"  {task.id}{'' if status == 'proven' else f' [{status}]'}: {task.description}")
    print("methods (and the tasks each one trains on):")
    for name, entry in method_entries().items():
        print(f"  {name}: {', '.join(entry.tasks()) or 'no registered task'}")
        if entry.description:
            print(f"      {entry.description}")
    return 0


def _check_methods(methods, tasks) -> None:
    """UserError, before any work, for a method that is not registered or does not fit a task."""
    from robo_arena.bench.registry import check_method
    from robo_arena.bench.tasks import get_task

    for task_id in tasks:
        task = get_task(task_id)
        for method in methods:
            check_method(method, task)



def _checked_specs(specs):
    """``specs``, each checked (:meth:`RunSpec.check`: task, method, seed, budget, target)."""
    for spec in specs:
        with _as_user_error(""):
            spec.check()
    return specs


def bench(args) -> int:
    from robo_arena.bench.grid import RunSpec, check_results_dir, run_grid
    from robo_arena.bench.report import write_report
    from robo_arena.bench.store import RunStore

    if args.scheduler is not None and args.executor != "dask":
        raise UserError(f"--scheduler {args.scheduler} needs --executor dask, not --executor {args.executor}")
    check_output_dir(args.out, "--out")
    tensorboard = _tensorboard_dir(args)
    _check_methods(args.methods, args.tasks)
    specs = _checked_specs([
        RunSpec(task, method, seed, budget=args.budget, target=args.target, cost_budget=args.cost_budget)
        for task in args.tasks
        for method in args.methods
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ])
    check_results_dir(args.out)
    started = time.perf_counter()
    results = run_grid(specs, args.out, executor=args.executor, n_workers=args.workers, scheduler=args.scheduler,
                       progress=not args.quiet, tensorboard=tensorboard)
    store = RunStore(args.out)
    try:
        with store.exclusive():  # one grid at a time writes the report, from every record there
            report = write_report(args.out)
    finally:
        store.close()
    log.info("%d runs in %s (%.0f s); report: %s", len(results), args.out, time.perf_counter() - started, report)
    print(report.read_text())
    return 0


def _tensorboard_dir(args):
    """``--tensorboard DIR``, checked (its libraries installed, a directory) before any run."""
    if args.tensorboard is None:
        return None
    from robo_arena.bench.watchers import check_tensorboard

    path = check_tensorboard(args.tensorboard)
    check_output_dir(path, "--tensorboard")
    return path


def train(args) -> int:
    from robo_arena.bench.grid import RunSpec, run_one

    tensorboard = _tensorboard_dir(args)
    _check_methods([args.method], [args.task])
    (spec,) = _checked_specs([RunSpec(args.task, args.method, args.seed, budget=args.budget, target=args.target,
                                      cost_budget=args.cost_budget)])
    result = run_one(spec, progress=not args.quiet, tensorboard=tensorboard)
    curve = result.pop("curve")
    for key, value in result.items():
        print(f"{key:>14}: {value}")
    print(f"{'curve':>14}: {len(curve)} samples (agent-steps, cost, best progress); last {curve[-1] if curve else None}")
    return 0


def calibrate(args) -> int:
    from robo_arena.bench.calibration import calibrate as write_calibration
    from robo_arena.bench.calibration import load_record, page_line
    from robo_arena.bench.tasks import get_task

    get_task(args.task)  # an unknown task id names the known ones before any work
    check_output_dir(args.out, "--out")
    started = time.perf_counter()
    path = write_calibration(args.task, args.out, quick=args.quick, method=args.method, budget=args.budget)
    record = load_record(args.task, args.out)
    print(f"wrote {path} and {path.with_suffix('.png')} ({time.perf_counter() - started:.0f} s)")
    print(page_line(record))
    return 0


def report(args) -> int:
    from robo_arena.bench.grid import RESULTS_FILE
    from robo_arena.bench.report import write_report
    from robo_arena.bench.results_page import grid_folders, write_results_page

    results = Path(args.results)
    check_output_dir(results, "results")
    if (results / RESULTS_FILE).exists():
        path = write_report(results)
        print(path.read_text())
        return 0
    grids = grid_folders(results)
    if not grids:
        log.error("robo-arena report: no %s in %s nor in its grid folders (%s/published/<grid>/ or %s/<grid>/)",
                  RESULTS_FILE, results, results, results)
        return 2
    check_output_file(args.page, "--page", (".md",))
    for folder in grids:  # every grid's folder, then the page, was checked before any is written
        check_output_dir(folder, "results")
    for folder in grids:
        log.info("report: %s", write_report(folder))
    log.info("results page: %s", write_results_page(results, args.page))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="robo-arena", description="robo_arena environments and baselines")
    from robo_arena import __version__  # the installed distribution's version

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback (and its cause) of a user error instead of one line")
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument("-v", "--verbose", action="store_const", const=1, dest="verbosity", default=0,
                          help="log debug lines too")
    loudness.add_argument("-q", "--quiet", action="store_const", const=-1, dest="verbosity",
                          help="log warnings and errors only; no progress bars")
    commands = parser.add_subparsers(dest="command", required=True)

    listing = commands.add_parser("list", help="list the environments, tasks and methods (and which tasks each fits)")
    listing.set_defaults(func=list_environments)

    playing = commands.add_parser("play", help="play an environment with a controller into a GIF or MP4")
    playing.add_argument("env", choices=ENVIRONMENTS, help="environment to play")
    playing.add_argument("--controller", choices=CONTROLLERS, default="bbr", help="who drives (default: bbr)")
    playing.add_argument("--set", type=_argument, action="append", default=[], metavar="NAME=VALUE",
                         help="an environment argument (repeatable), e.g. --set n_cars=2 --set track=oval")
    playing.add_argument("--steps", type=whole_number(1), default=3000, help="steps to play at most")
    playing.add_argument("--seed", type=whole_number(0), default=0, help="reset seed")
    playing.add_argument("--frame-every", type=whole_number(1), default=4, help="keep every k-th frame")
    playing.add_argument("--out", default="race.gif", help="output file (.gif or .mp4)")
    playing.set_defaults(func=play)

    training = commands.add_parser("train", help="train one method on one task with one seed")
    training.add_argument("method", help="method name (see `list`: the registered methods and the tasks each fits)")
    training.add_argument("--task", default="race-clean-laps-v0", help="task id (see `list`)")
    training.add_argument("--seed", type=whole_number(0, 2**32 - 1), default=0, help="seed")
    training.add_argument("--budget", type=whole_number(1), default=None, help="agent-steps (default: the task's)")
    training.add_argument("--cost-budget", type=whole_number(1), default=None, metavar="N",
                          help="also stop a run once its cost can no longer come out below N (the task's "
                               "cost units): censored at N or more")
    training.add_argument("--target", type=number(), default=None,
                          help="a smaller success target for quick runs")
    training.add_argument("--tensorboard", default=None, metavar="DIR",
                          help="log the run's scalars (agent-steps, cost, score) for TensorBoard in DIR "
                               "(needs the tensorboard extra)")
    training.set_defaults(func=train)

    benching = commands.add_parser("bench", help="run a grid of methods x tasks x seeds and write the report")
    benching.add_argument("--tasks", nargs="+", default=["race-clean-laps-v0"], help="task ids (see `list`)")
    benching.add_argument("--methods", nargs="+", default=["bbr", "random"],
                          help="method names (see `list`: the registered methods and the tasks each fits)")
    benching.add_argument("--seeds", type=whole_number(1), default=3, help="number of seeds per (task, method)")
    benching.add_argument("--first-seed", type=whole_number(0), default=0, help="first seed")
    benching.add_argument("--budget", type=whole_number(1), default=None,
                          help="agent-steps per run (default: the task's)")
    benching.add_argument("--cost-budget", type=whole_number(1), default=None, metavar="N",
                          help="also stop a run once its cost can no longer come out below N (the task's "
                               "cost units): censored at N or more")
    benching.add_argument("--target", type=number(), default=None,
                          help="a smaller success target for quick runs (the task id records it)")
    benching.add_argument("--executor", choices=("serial", "process", "dask"), default="serial")
    benching.add_argument("--workers", type=whole_number(1), default=None, help="workers for process/dask")
    benching.add_argument("--scheduler", default=None, metavar="ADDRESS",
                          help="with --executor dask: an existing Dask scheduler, e.g. tls://host:8786 "
                               "(TLS from Dask's configuration; see docs/distributed.md)")
    benching.add_argument("--out", default="results", help="results directory (re-running skips finished runs)")
    benching.add_argument("--tensorboard", default=None, metavar="DIR",
                          help="log every run's scalars for TensorBoard in DIR/<task>/<method>/seed<k> "
                               "(needs the tensorboard extra)")
    benching.set_defaults(func=bench)

    calibrating = commands.add_parser("calibrate", help="write a task's calibration record and plot")
    calibrating.add_argument("task", help="task id (see `list`)")
    calibrating.add_argument("--out", default="results/calibration", help="folder of the records and plots")
    calibrating.add_argument("--quick", action="store_true",
                             help="fewer noise levels, seeds and episodes (a smoke check, marked quick)")
    calibrating.add_argument("--method", default=None,
                             help="run this registered method once (seed 0) as the learning reference "
                                  "instead of taking the task's committed grid records")
    calibrating.add_argument("--budget", type=whole_number(1), default=None,
                             help="agent-steps of the --method run (default: the task's)")
    calibrating.set_defaults(func=calibrate)

    reporting = commands.add_parser("report", help="write the Markdown report of a results directory")
    reporting.add_argument("results", help="a results directory, or a directory of grids (results/)")
    reporting.add_argument("--page", default="docs/results.md",
                           help="where a directory of grids writes its results page (default: docs/results.md)")
    reporting.set_defaults(func=report)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.quiet = args.verbosity < 0
    try:
        with _logging(args.verbosity):
            return args.func(args)
    except UserError as error:
        if args.debug:
            raise
        print(f"robo-arena: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
