"""Evolve the frozen opponents of the hunt-v1 / evade-v1 pool (seed 004's GA against the BBR).

For each side (``predator``, ``prey``) seed 004's GA (``GA.preset("seed004")``, scaled like
``ga-seed004``: 1 elite x 19 mutants, 2 epochs with switched starts per genome, Eq. 4 fitness)
evolves the recurrent network (:meth:`baselines.controllers.Recurrent.seed004`, 18 inputs)
against the other side's BBR in the obstacle arena. After each generation the elite is
re-scored (:func:`baselines.harness_methods.rescored_elite`); the re-scored elite of every
generation in ``--snapshots`` is written as a pool file
(:class:`robo_arena.envs.predator_prey.opponents.FrozenRecurrent`), named
``{side}-ga-s{seed}-g{generation:02d}.npz``, with its provenance in the file's ``note``::

    nice -n 10 python -m baselines.studies.hunt_pool --side prey --seed 0 --snapshots 3 12 \\
        --out robo_arena/envs/predator_prey/opponents

The pool version that lists the files (``POOLS`` in :mod:`robo_arena.envs.predator_prey.opponents`)
pins their SHA-256, so a file is evolved once and then only read.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from robo_arena.envs.predator_prey.opponents import FrozenRecurrent

FIRST_SEED = 70_000  # reset seeds of the evolution's epochs: apart from every task's evaluation seeds


def genome_to_network(network, genome: np.ndarray, role: str, name: str) -> FrozenRecurrent:
    """The frozen-network form of one genome of ``Recurrent.seed004`` (its six weight blocks)."""
    params = network.from_genomes(np.asarray(genome, float)[None])
    return FrozenRecurrent(params.w_in.weights[0], params.w_in.bias[0, 0], params.w_hh[0],
                           params.w_out.weights[0], params.w_out.bias[0, 0], params.w_oo[0], role=role, name=name)


def evolve(side: str, seed: int, snapshots: list[int], out: Path, population: int = 20, epochs: int = 2) -> list[Path]:
    from baselines.bbr.predator_prey import PredatorBBR, PreyBBR, TeamPolicy
    from baselines.controllers import Recurrent
    from baselines.evolution import GA
    from baselines.harness_methods import GenomeRobot, play_pairing, rescored_elite
    from robo_arena import predator_prey_v0

    env = predator_prey_v0.parallel_env(arena="obstacles", max_cycles=200)
    config = env.config
    network = Recurrent.seed004(n_in=18)
    rng = np.random.default_rng([FIRST_SEED, seed, 0 if side == "predator" else 1])
    algorithm = GA.preset("seed004", network.n_params, rng, pop_size=population, n_elite=max(1, population // 20))
    rescore_rng = np.random.default_rng([FIRST_SEED, seed, 2])
    index = 0 if side == "predator" else 1

    def pairing(genome):
        if side == "predator":
            return TeamPolicy(GenomeRobot(network, genome), PreyBBR(config.rod_fov, False))
        return TeamPolicy(PredatorBBR(config.rod_fov, False), GenomeRobot(network, genome))

    written = []
    epoch = 0
    for generation in range(1, max(snapshots) + 1):
        genomes = algorithm.ask()
        fitness = np.zeros(len(genomes))
        for i, genome in enumerate(genomes):
            fitness[i] = play_pairing(env, pairing(genome), rng, epoch, epochs)[index]
            epoch += epochs
        algorithm.tell(fitness)
        elite = rescored_elite(genomes, fitness, lambda g: play_pairing(env, pairing(g), rescore_rng, 0, 3)[index])
        print(f"{side} generation {generation}: best {fitness.max():.3f} mean {fitness.mean():.3f}", flush=True)
        if generation in snapshots:
            name = f"{side}-ga-s{seed}-g{generation:02d}"
            path = out / f"{name}.npz"
            note = (f"seed 004 GA (population {population}, 1 elite x {population - 1} mutants, {epochs} epochs a "
                    f"genome, Eq. 4) against the BBR {'prey' if side == 'predator' else 'predator'}, obstacle arena; "
                    f"re-scored elite of generation {generation}, seed {seed} (baselines.studies.hunt_pool)")
            genome_to_network(network, elite, side, name).save(path, note=note)
            written.append(path)
            print(f"wrote {path}", flush=True)
    env.close()
    return written


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", choices=("predator", "prey"), required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--snapshots", type=int, nargs="+", default=[3, 12])
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    if min(args.snapshots) < 1:
        parser.error(f"--snapshots {args.snapshots}: generations are counted from 1")
    args.out.mkdir(parents=True, exist_ok=True)
    evolve(args.side, args.seed, sorted(set(args.snapshots)), args.out)


if __name__ == "__main__":
    main()
