"""Arithmetic floors of the PROSE stages: the seconds each would take at the machine's GEMM rate.

A floor is the floating-point work a stage does (counted from the code, per stage below)
divided by the single-thread float32 GEMM rate measured here (:func:`gemm_rate`); the ratio
measured / floor says how far each stage is from running at matrix-product speed.

- ViT (appearance): analytic transformer count per crop, crops = 1 (anchor) + (N - 1) x R
  rotations, at the GEMM rate x the cores (onnxruntime's default thread pool uses all). Per block of T tokens and width d: 24 T d^2 (QKV, projection, 4 d MLP) +
  4 T^2 d (scores and weighted sum); patch embedding 2 P (3 p^2) d; blocks 0..cut.
- Matching: 2 W_i W_j F per nearest-neighbour search (a W_i x F x W_j product) for the
  (N - 1) coarse maps and the N (N - 1) blocks of S (the single-modality matches left out).
- Sync, sparse solver, per iteration (:mod:`prose.sync.sparse`, :mod:`prose.sync._kernels`):
  two SpMM and one SDDMM of 2 nnz k each, two V x k x k Gram matrices (V k^2 each: numpy
  computes F^T F by syrk, one triangle), four
  triangular solves with V x k right-hand sides (V k^2 each); dense solver
  (:mod:`prose.sync.dense`): four V x V x k products (2 V^2 k each), the two Grams and two
  V x k x k products by the ridge inverses (2 V k^2 each; the k x k inverses left out);
  spectral solver (:mod:`prose.sync.spectral`), one solve: the d Lanczos vectors of length V
  orthogonalised once (2 V d^2), the least any Lanczos run to d eigenvectors does (ARPACK's
  restarts and the d products with the sparse W, 2 nnz(W) d, left out).
- Registration: per RANSAC hypothesis the residuals of m correspondences as one (m x 17) x 17
  product (2 x 17 m) and the 3-point Kabsch (~300 flops); per verification candidate the
  ICP steps (moving W samples, 18 flops each, and the 3 x 3 cross-covariance, 18 more) and
  both directions of the view check (move + project the samples, 27 flops each, and the
  photometric pixels, 27 flops each). The KD-tree searches, gathers and comparisons are not
  counted: this floor is arithmetic only.

The geometry stage (FPFH) has no GEMM-shaped work and no floor here.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

#: Kabsch on three correspondences: centroids, 3 x 3 cross-covariance, 3 x 3 SVD, rotation.
KABSCH_FLOPS = 300
#: Columns of the expanded residual product of :func:`prose.registration._squared_residuals`.
RESIDUAL_TERMS = 17


def _rate(flops: float, run, repeats: int) -> float:
    """flops / the median seconds of ``repeats`` calls of ``run`` (after one warm-up)."""
    run()
    seconds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        seconds.append(time.perf_counter() - t0)
    return flops / statistics.median(seconds)


def gemm_rate(size: int = 2048, repeats: int = 5) -> float:
    """Float32 GEMM rate in flop/s: the median of ``repeats`` (size x size) @ (size x size) products."""
    rng = np.random.default_rng(0)
    a, b = rng.random((size, size), dtype=np.float32), rng.random((size, size), dtype=np.float32)
    return _rate(2.0 * size**3, lambda: a @ b, repeats)


def gram_rate(rows: int, rank: int, repeats: int = 5) -> float:
    """Float32 rate in flop/s of the sync's tall-skinny Gram matrix F^T F for F of (rows, rank).

    numpy computes ``F.T @ F`` as a symmetric rank-k update (BLAS syrk): rows x rank x (rank + 1) flops.
    """
    f = np.random.default_rng(0).random((rows, rank), dtype=np.float32)
    return _rate(float(rows) * rank * (rank + 1), lambda: f.T @ f, repeats)


def vit_flops_per_crop(crop: int, blocks: int, patch: int = 14, width: int = 384) -> float:
    """Flops of one (crop x crop) image through patch embedding and ``blocks`` ViT blocks."""
    patches = (crop // patch) ** 2
    tokens = patches + 1  # + CLS
    embed = 2.0 * patches * 3 * patch**2 * width
    block = 24.0 * tokens * width**2 + 4.0 * tokens**2 * width
    return embed + blocks * block


def matching_flops(sizes: list[int], feature_dim: int) -> float:
    """Flops of the nearest-neighbour products: (N - 1) coarse maps from the first instance and all blocks of S."""
    anchor, rest = sizes[0], sizes[1:]
    coarse = sum(2.0 * anchor * w * feature_dim for w in rest)
    similarity = sum(2.0 * wi * wj * feature_dim for i, wi in enumerate(sizes) for j, wj in enumerate(sizes) if i != j)
    return coarse + similarity


def sync_flops(solver: str, samples: int, rank: int, candidates: int, iterations: int) -> float:
    """Flops of a sync solve on V = ``samples`` at ``rank``: ``iterations`` MatchALS iterations of the sparse
    (``candidates`` = nnz) or dense solver, or the spectral solver's one Lanczos run."""
    if solver == "spectral":
        return 2.0 * samples * rank**2
    factors = 2.0 * samples * rank**2 + 4.0 * samples * rank**2  # two Grams; the ridge solves or inverse products
    if solver == "sparse":
        return iterations * (3 * 2.0 * candidates * rank + factors)
    return iterations * (4 * 2.0 * samples**2 * rank + factors)


def ransac_flops(hypotheses: int, correspondences: int) -> float:
    """Flops of ``hypotheses`` 3-point hypotheses scored over ``correspondences`` matches."""
    return hypotheses * (KABSCH_FLOPS + 2.0 * RESIDUAL_TERMS * correspondences)


def verification_flops(candidates: int, samples: int, icp_steps: int, photometric_pixels: int) -> float:
    """Flops of ``candidates`` verified poses: ICP steps on ``samples`` points, then both view checks."""
    icp = icp_steps * samples * (18 + 18)
    view = 2 * samples * 27 + (2 * photometric_pixels * 27 if photometric_pixels else 0)
    return candidates * (icp + view)
