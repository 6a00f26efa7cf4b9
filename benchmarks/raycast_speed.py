"""Ray-casting speed: brute force vs SegmentCuller candidates.

Run:  .venv/bin/python benchmarks/raycast_speed.py

Builds a closed corridor (wobbly oval centreline, walls at +-5 m, segments =
left wall edges then right wall edges) with ~300 and ~2000 segments and times
``cast_fans`` for C = 1, 8, 16, 160 fans x 19 rays (-90..90 deg every 10 deg),
range 200 m.  "culled" = ``SegmentCuller.cast_fans`` (heading-bin lookup +
candidate gather + cast); "dist" = ``SegmentCuller.cast_fans(..., return_index=False)``
(distances only: each fan's own candidates, unpadded, the path the race's rangefinders use);
"cand" = ``cast_fans(..., candidates=...)`` with the candidate table lookup done outside the
timed call.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robo_arena.sim.raycast import SegmentCuller, cast_fans  # noqa: E402

FAN19 = np.deg2rad(np.arange(-90, 91, 10))
MAX_RANGE = 200.0


def corridor(n, scale=1.0, half_width=5.0):
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = scale * (80.0 + 12.0 * np.cos(3 * th) + 6.0 * np.sin(2 * th))
    c = np.stack([r * np.cos(th), 0.8 * r * np.sin(th)], axis=1)
    tang = np.roll(c, -1, axis=0) - np.roll(c, 1, axis=0)
    tang /= np.linalg.norm(tang, axis=1, keepdims=True)
    nrm = np.stack([-tang[:, 1], tang[:, 0]], axis=1)
    left, right = c + half_width * nrm, c - half_width * nrm
    seg_a = np.concatenate([left, right])
    seg_b = np.concatenate([np.roll(left, -1, axis=0), np.roll(right, -1, axis=0)])
    return c, nrm, seg_a, seg_b


def random_origins(rng, c, nrm, count, max_lat=4.5):
    n = c.shape[0]
    i = rng.integers(0, n, count)
    j = (i + 1) % n
    f = rng.random(count)[:, None]
    lam = rng.uniform(-max_lat, max_lat, count)[:, None]
    p = (1 - f) * (c[i] + lam * nrm[i]) + f * (c[j] + lam * nrm[j])
    st = np.argmin(((p[:, None, :] - c[None, :, :]) ** 2).sum(axis=2), axis=1)
    return p, st


def per_call_us(fn, budget_s=0.25, min_reps=5):
    fn()
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-6)
    reps = max(min_reps, int(budget_s / one / 5))
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps)
    return best * 1e6


def main():
    rng = np.random.default_rng(0)
    for n, scale in [(150, 1.0), (1000, 5.0)]:
        c, nrm, sa, sb = corridor(n, scale)
        lat = np.linspace(-4.5, 4.5, 5)
        stations = c[:, None, :] + lat[None, :, None] * nrm[:, None, :]
        t0 = time.perf_counter()
        cul = SegmentCuller(sa, sb, stations, MAX_RANGE)
        build = time.perf_counter() - t0
        print(f"\ncorridor: M={sa.shape[0]} segments, S={n} stations x 5 points, "
              f"seg length ~{np.linalg.norm(sb - sa, axis=1).mean():.2f} m")
        print(f"  culler build {build:.2f} s, K={cul.width} "
              f"(mean {cul.counts.mean():.0f}, median {np.median(cul.counts):.0f} candidates per station/bin)")
        print(f"  {'C':>4} {'brute us':>10} {'culled us':>10} {'dist us':>9} {'cand us':>9} {'brute/culled':>13}  "
              "max|diff| m (culled, dist)")
        for cc in (1, 8, 16, 160):
            o, st = random_origins(rng, c, nrm, cc)
            h = rng.uniform(-np.pi, np.pi, cc)
            cand = cul.candidates(st, h)
            d_b, _ = cast_fans(o, h, FAN19, sa, sb, MAX_RANGE)
            d_c, _ = cul.cast_fans(o, h, FAN19, st)
            d_d, _ = cul.cast_fans(o, h, FAN19, st, return_index=False)
            tb = per_call_us(lambda: cast_fans(o, h, FAN19, sa, sb, MAX_RANGE))
            tc = per_call_us(lambda: cul.cast_fans(o, h, FAN19, st))
            td = per_call_us(lambda: cul.cast_fans(o, h, FAN19, st, return_index=False))
            tk = per_call_us(lambda: cast_fans(o, h, FAN19, sa, sb, MAX_RANGE, candidates=cand))
            print(f"  {cc:>4} {tb:>10.1f} {tc:>10.1f} {td:>9.1f} {tk:>9.1f} {tb / tc:>13.1f}  "
                  f"{np.abs(d_b - d_c).max():.2e}, {np.abs(d_b - d_d).max():.2e}")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")
