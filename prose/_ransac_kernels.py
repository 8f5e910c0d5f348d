"""RANSAC's compiled kernels: the 3-point hypotheses in closed form, and their inlier counts.

:func:`column_counts_below` counts each hypothesis's inliers from its column of squared
residuals without a boolean temporary (exact: the counts of ``np.count_nonzero(d < x, axis=0)``).

:func:`triplet_kabsch`: for one triplet with centred points s_i, d_i (i = 1..3) the rotation R maximising
tr(R sum_i s_i d_i^T) -- the least-squares rotation :func:`prose.registration.kabsch_batch`
finds by SVD -- maps the source triangle's plane onto the target's: in orthonormal plane
coordinates it is the best 2 x 2 orthogonal map of the two triangles (a rotation or a
reflection, whichever fits better), the normal flipped with a reflection so that R stays proper
(:func:`_planar_rotation`). Where the rotation is determined (neither triangle flat, rank 2
cross-covariance) this is the SVD's optimum, equal to rounding (about 1e-14; test). A flat
triangle (collinear or repeated points: any rotation about the line is optimal) goes to Horn's
quaternion instead (Horn 1987, "Closed-form solution of absolute orientation using unit
quaternions", Sec. 4): the eigenvector of the largest eigenvalue of his symmetric 4 x 4 matrix
of the cross-covariance, by cyclic Jacobi sweeps, which is one of the optima as the SVD's is.
What it saves: docs/throughput.md, "RANSAC compiled".
"""

from __future__ import annotations

import numba
import numpy as np

#: Jacobi sweeps at most; 4 x 4 symmetric matrices converge in about 4-6.
MAX_SWEEPS = 24


def triplet_kabsch(src: np.ndarray, dst: np.ndarray, triplets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rigid transforms of many 3-point subsets of one correspondence set.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points, metres.
    triplets : (b, 3) int64
        Indices into the rows of ``src`` / ``dst``, each in [0, m).

    Returns
    -------
    R : (b, 3, 3) float64
        Proper rotations.
    t : (b, 3) float64
        Translations: ``dst[triplets[k]] ≈ src[triplets[k]] @ R[k]^T + t[k]``.
    """
    src = np.ascontiguousarray(src, dtype=np.float64)
    dst = np.ascontiguousarray(dst, dtype=np.float64)
    triplets = np.ascontiguousarray(triplets, dtype=np.int64)
    if src.ndim != 2 or src.shape[1] != 3 or dst.shape != src.shape:
        raise ValueError(f"src and dst must be (m, 3) of one shape; got {src.shape} and {dst.shape}")
    if triplets.ndim != 2 or triplets.shape[1] != 3:
        raise ValueError(f"triplets must be (b, 3); got {triplets.shape}")
    if triplets.size and (triplets.min() < 0 or triplets.max() >= src.shape[0]):
        raise ValueError(f"triplets must index rows [0, {src.shape[0]}); got [{triplets.min()}, {triplets.max()}]")
    R = np.empty((triplets.shape[0], 3, 3))
    t = np.empty((triplets.shape[0], 3))
    _triplet_poses(src, dst, triplets, R, t)
    return R, t


def column_counts_below(values: np.ndarray, limit: float) -> np.ndarray:
    """Entries below ``limit`` in each column of ``values`` (m, b) float64: (b,) int64."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    if values.ndim != 2:
        raise ValueError(f"values must be (m, b); got shape {values.shape}")
    counts = np.zeros(values.shape[1], dtype=np.int64)
    _column_counts_below(values, float(limit), counts)
    return counts


@numba.njit(cache=True, nogil=True)
def _column_counts_below(values, limit, counts):
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            counts[j] += values[i, j] < limit


@numba.njit(cache=True, nogil=True)
def _triplet_poses(src, dst, triplets, R, t):
    P = np.empty((3, 3))  # the triplet's centred source points (rows)
    Q = np.empty((3, 3))  # and target points
    E = np.empty((3, 3))  # a source-plane basis (rows: e1, e2, normal)
    F = np.empty((3, 3))  # the target plane's
    H = np.empty((3, 3))
    N = np.empty((4, 4))
    V = np.empty((4, 4))
    ms = np.empty(3)
    md = np.empty(3)
    for b in range(triplets.shape[0]):
        i0, i1, i2 = triplets[b, 0], triplets[b, 1], triplets[b, 2]
        for r in range(3):
            ms[r] = (src[i0, r] + src[i1, r] + src[i2, r]) / 3.0
            md[r] = (dst[i0, r] + dst[i1, r] + dst[i2, r]) / 3.0
            P[0, r], P[1, r], P[2, r] = src[i0, r] - ms[r], src[i1, r] - ms[r], src[i2, r] - ms[r]
            Q[0, r], Q[1, r], Q[2, r] = dst[i0, r] - md[r], dst[i1, r] - md[r], dst[i2, r] - md[r]
        if not (_plane_basis(P, E) and _plane_basis(Q, F) and _planar_rotation(P, Q, E, F, R[b])):
            for r in range(3):
                for c in range(3):
                    H[r, c] = P[0, r] * Q[0, c] + P[1, r] * Q[1, c] + P[2, r] * Q[2, c]
            _horn_matrix(H, N)
            _jacobi_eigen(N, V)
            best = 0
            for k in range(1, 4):
                if N[k, k] > N[best, best]:
                    best = k
            _quaternion_rotation(V[0, best], V[1, best], V[2, best], V[3, best], R[b])
        for r in range(3):
            t[b, r] = md[r] - (R[b, r, 0] * ms[0] + R[b, r, 1] * ms[1] + R[b, r, 2] * ms[2])


#: A triangle is flat for the planar solution when sin^2 of its angle at the first vertex is below this.
FLAT_SIN2 = 1e-16


@numba.njit(cache=True, nogil=True)
def _plane_basis(P, E):
    """Rows of ``E`` (3, 3): an orthonormal basis of the plane of the three rows of ``P`` and its
    normal; False (``E`` undefined) when the triangle is flat (:data:`FLAT_SIN2`)."""
    u0, u1, u2 = P[1, 0] - P[0, 0], P[1, 1] - P[0, 1], P[1, 2] - P[0, 2]
    v0, v1, v2 = P[2, 0] - P[0, 0], P[2, 1] - P[0, 1], P[2, 2] - P[0, 2]
    n0, n1, n2 = u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0
    uu, nn = u0 * u0 + u1 * u1 + u2 * u2, n0 * n0 + n1 * n1 + n2 * n2
    if not nn > FLAT_SIN2 * uu * (v0 * v0 + v1 * v1 + v2 * v2):
        return False
    lu, ln = np.sqrt(uu), np.sqrt(nn)
    E[0, 0], E[0, 1], E[0, 2] = u0 / lu, u1 / lu, u2 / lu
    E[2, 0], E[2, 1], E[2, 2] = n0 / ln, n1 / ln, n2 / ln
    E[1, 0] = E[2, 1] * E[0, 2] - E[2, 2] * E[0, 1]
    E[1, 1] = E[2, 2] * E[0, 0] - E[2, 0] * E[0, 2]
    E[1, 2] = E[2, 0] * E[0, 1] - E[2, 1] * E[0, 0]
    return True


@numba.njit(cache=True, nogil=True)
def _planar_rotation(P, Q, E, F, R):
    """The least-squares rotation of the centred triangle ``P`` onto ``Q`` (rows), from their plane
    bases ``E`` and ``F``: in plane coordinates a_i = E P_i, b_i = F Q_i the best orthogonal 2 x 2
    map G of sum_i a_i b_i^T = M is a rotation (c, s) ~ (m00 + m11, m01 - m10) or a reflection
    (c, s) ~ (m00 - m11, m01 + m10), whichever reaches the larger tr(G M); the normal follows
    with det G, so R = F^T diag(G, det G) E is proper. Written into ``R``; False when M vanishes."""
    m00 = m01 = m10 = m11 = 0.0
    for i in range(3):
        a0 = E[0, 0] * P[i, 0] + E[0, 1] * P[i, 1] + E[0, 2] * P[i, 2]
        a1 = E[1, 0] * P[i, 0] + E[1, 1] * P[i, 1] + E[1, 2] * P[i, 2]
        b0 = F[0, 0] * Q[i, 0] + F[0, 1] * Q[i, 1] + F[0, 2] * Q[i, 2]
        b1 = F[1, 0] * Q[i, 0] + F[1, 1] * Q[i, 1] + F[1, 2] * Q[i, 2]
        m00 += a0 * b0
        m01 += a0 * b1
        m10 += a1 * b0
        m11 += a1 * b1
    rc, rs = m00 + m11, m01 - m10
    fc, fs = m00 - m11, m01 + m10
    rotation, reflection = rc * rc + rs * rs, fc * fc + fs * fs
    if not max(rotation, reflection) > 0.0:
        return False
    if rotation >= reflection:
        norm = np.sqrt(rotation)
        c, s, det = rc / norm, rs / norm, 1.0
        g00, g01, g10, g11 = c, -s, s, c
    else:
        norm = np.sqrt(reflection)
        c, s, det = fc / norm, fs / norm, -1.0
        g00, g01, g10, g11 = c, s, s, -c
    for r in range(3):
        # row r of F^T G': (F[0, r], F[1, r], F[2, r]) times diag(G, det)
        x0 = F[0, r] * g00 + F[1, r] * g10
        x1 = F[0, r] * g01 + F[1, r] * g11
        x2 = F[2, r] * det
        for c in range(3):
            R[r, c] = x0 * E[0, c] + x1 * E[1, c] + x2 * E[2, c]
    return True


@numba.njit(cache=True, nogil=True)
def _horn_matrix(H, N):
    """Horn's N (4, 4) of a cross-covariance H (3, 3), written into ``N``."""
    xx, xy, xz = H[0, 0], H[0, 1], H[0, 2]
    yx, yy, yz = H[1, 0], H[1, 1], H[1, 2]
    zx, zy, zz = H[2, 0], H[2, 1], H[2, 2]
    N[0, 0], N[0, 1], N[0, 2], N[0, 3] = xx + yy + zz, yz - zy, zx - xz, xy - yx
    N[1, 1], N[1, 2], N[1, 3] = xx - yy - zz, xy + yx, zx + xz
    N[2, 2], N[2, 3] = -xx + yy - zz, yz + zy
    N[3, 3] = -xx - yy + zz
    for r in range(4):
        for c in range(r):
            N[r, c] = N[c, r]


@numba.njit(cache=True, nogil=True)
def _jacobi_eigen(A, V):
    """Cyclic Jacobi on a symmetric (4, 4) ``A``: A becomes diagonal (its eigenvalues), V its eigenvectors (columns)."""
    for r in range(4):
        for c in range(4):
            V[r, c] = 1.0 if r == c else 0.0
    for _ in range(MAX_SWEEPS):
        off, total = 0.0, 0.0
        for r in range(4):
            total += A[r, r] * A[r, r]
            for c in range(r + 1, 4):
                off += A[r, c] * A[r, c]
        if off <= 1e-36 * (total + 2.0 * off):
            return
        for p in range(3):
            for q in range(p + 1, 4):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    tan = 0.5 / theta
                else:
                    tan = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        tan = -tan
                cos = 1.0 / np.sqrt(tan * tan + 1.0)
                sin = tan * cos
                for k in range(4):  # A <- A J
                    akp, akq = A[k, p], A[k, q]
                    A[k, p] = cos * akp - sin * akq
                    A[k, q] = sin * akp + cos * akq
                for k in range(4):  # A <- J^T A
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k] = cos * apk - sin * aqk
                    A[q, k] = sin * apk + cos * aqk
                A[p, q] = 0.0
                A[q, p] = 0.0
                for k in range(4):  # V <- V J
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p] = cos * vkp - sin * vkq
                    V[k, q] = sin * vkp + cos * vkq


@numba.njit(cache=True, nogil=True)
def _quaternion_rotation(w, x, y, z, R):
    """The rotation (3, 3) of the quaternion (w, x, y, z), normalised first, written into ``R``."""
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    R[0, 0], R[0, 1], R[0, 2] = w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z
