"""Time of one step's action check (check_action_batch) now and at another git revision,
interleaved A/B in one run: ``python benchmarks/action_validation_speed.py REV``."""

import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
from gymnasium import spaces

from robo_arena.sim import validation as new

ROOT = Path(__file__).resolve().parents[1]


def old_module(rev: str):
    source = subprocess.run(["git", "show", f"{rev}:robo_arena/sim/validation.py"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout
    folder = tempfile.mkdtemp()
    (Path(folder) / "validation_at_rev.py").write_text(source)
    sys.path.insert(0, folder)
    import validation_at_rev

    return validation_at_rev


def main(rev: str) -> None:
    old = old_module(rev)
    box = spaces.Box(np.array([-1, 0, 0], np.float32), np.array([1, 1, 1], np.float32))
    cases = (("Box(3) x 8 agents", box, 8), ("MultiDiscrete([3, 3]) x 16 agents", spaces.MultiDiscrete([3, 3]), 16))
    for name, space, n in cases:
        agents = [f"car_{i}" for i in range(n)]
        actions = {a: space.sample().astype(np.float32) for a in agents}
        for _ in range(3):
            t_old = min(timeit.repeat(lambda: old.check_action_batch(actions, agents, agents, space), number=2000,
                                      repeat=5)) / 2000 * 1e6
            t_new = min(timeit.repeat(lambda: new.check_action_batch(actions, agents, agents, space), number=2000,
                                      repeat=5)) / 2000 * 1e6
            print(f"{name}: {rev} {t_old:.1f} us, now {t_new:.1f} us, now / {rev} {t_new / t_old:.2f}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "HEAD")
