"""Where the sparse synchroniser's time goes, per instance count (CPU seconds, cProfile).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/profile_sync.py [--counts 10 30 59]
        [--iterations 3] [--ranks 3 2]

On a planted problem of N instances x W = 400 points (universe 1000, 80 % wrong coarse
matches: one nearest-neighbour entry per row and ordered pair, as PROSE's S), the sparse
solver runs ``--iterations`` iterations under cProfile at each rank (multiples of W).
Printed per row, in CPU seconds: building the candidate set (with the values of W on it and
the block pointers of the kernels), then per iteration the SpMM
and SDDMM kernels, the two ridge solves (k x k Cholesky and the triangular solves with the
V x k right-hand sides), and the rest of the loop (BLAS Gram matrices, the element-wise kernels);
and the projection to 40 iterations.
CPU time, not wall time: on a loaded shared machine the wall clock mostly measures the
other processes.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

import numpy as np

from machine import describe_machine

from prose.sync import synchronise
from prose.testing import planted as pp



def _seconds(stats: pstats.Stats, name: str, own: bool = False) -> float:
    """Total (or own) seconds of the profiled functions called ``name``."""
    return sum(v[2] if own else v[3] for (_, _, fn), v in stats.stats.items() if fn == name)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--counts", type=int, nargs="+", default=[10, 30, 59])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--ranks", type=float, nargs="+", default=[3.0, 2.0], help="ranks as multiples of W")
    args = parser.parse_args(argv)
    print(describe_machine(("numpy", "scipy", "numba")), flush=True)
    S, off, _ = pp.planted(instances=3, universe=100, visible=40, seed=0)
    synchronise(S, off, max_iterations=1, rng=np.random.default_rng(0))  # compile / load the kernels
    print(f"{'N':>3} {'V':>6} {'rank':>5} {'nnz':>9} {'pattern':>8} {'spmm/it':>8} {'sddmm/it':>8} {'ridge/it':>7} "
          f"{'blas+rest/it':>12} {'s/it':>6} {'40 it':>6} {'cpu/wall':>8}", flush=True)
    for n in args.counts:
        S, off, _ = pp.planted(instances=n, universe=1000, visible=400, wrong=0.8, seed=0)
        for per in args.ranks:
            profile = cProfile.Profile(time.process_time)
            wall = time.perf_counter()
            cpu = time.process_time()
            profile.enable()
            result = synchronise(S, off, rank=int(per * 400), max_iterations=args.iterations, tol=1e-12,
                                 rng=np.random.default_rng(0))
            profile.disable()
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
            stats = pstats.Stats(profile)
            pattern = sum(_seconds(stats, name) for name in ("candidate_pattern", "gather", "block_pointers"))
            spmm, sddmm = _seconds(stats, "spmm") / args.iterations, _seconds(stats, "sddmm") / args.iterations
            ridge = _seconds(stats, "ridge_solve") / args.iterations
            rest = (_seconds(stats, "_solve", own=True) + _seconds(stats, "gram") + _seconds(stats, "penalised_target")
                    + _seconds(stats, "project_and_update")) / args.iterations
            per_iteration = spmm + sddmm + ridge + rest
            print(f"{n:>3} {int(off[-1]):>6} {result.rank:>5} {result.candidates:>9} {pattern:>8.2f} {spmm:>8.2f} "
                  f"{sddmm:>8.2f} {ridge:>7.2f} {rest:>12.2f} {per_iteration:>6.2f} {pattern + 40 * per_iteration:>6.0f} "
                  f"{cpu / wall:>8.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
