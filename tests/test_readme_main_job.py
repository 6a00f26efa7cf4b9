"""The README's main job is a command that runs: its `robo-arena bench` arguments parse, name
registered tasks and methods that fit them, and its grid has a learning method, the hand-coded
BBR and a method that does not reach the target beside each other (docs: README "Two commands")."""

import shlex
from pathlib import Path

from robo_arena import cli
from robo_arena.bench.grid import RunSpec

ROOT = Path(__file__).resolve().parents[1]


def _main_job_argv() -> list[str]:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("Main job"):]
    block = section[section.index("```bash") + len("```bash"):section.index("```", section.index("```bash") + 7)]
    command = next(part for part in block.split("&&") if "robo-arena bench" in part)
    words = shlex.split(command)
    return words[words.index("robo-arena") + 1:]


def test_the_readme_main_job_is_a_valid_grid():
    args = cli.build_parser().parse_args(_main_job_argv())
    assert args.command == "bench"
    cli._check_methods(args.methods, args.tasks)  # registered, and each fits each task
    specs = cli._checked_specs([RunSpec(task, method, seed, budget=args.budget, target=args.target)
                                for task in args.tasks for method in args.methods
                                for seed in range(args.first_seed, args.first_seed + args.seeds)])
    assert len(specs) == len(args.tasks) * len(args.methods) * args.seeds
    assert "bbr" in args.methods and "ppo" in args.methods and len(args.methods) >= 3
    assert args.budget is not None and args.out == "results/quick"
