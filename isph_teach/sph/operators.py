r"""Discrete SPH operators on a :class:`~isph_teach.sph.neighbours.PairList`.

Notation (De Leffe et al., eqs. 4-5): ``r_ij = r_i - r_j``,
``grad W_ij = grad_i W(|r_ij|)`` (it points from i towards j), ``omega_j`` the particle
volume. All sums run over the neighbours j of i.

* :func:`gradient_plus`   G+{p}_i = sum_j omega_j (p_j + p_i) grad W_ij           (eq. 4)
* :func:`gradient_minus`  G-{p}_i = sum_j omega_j (p_j - p_i) grad W_ij
* :func:`divergence_minus` D-{u}_i = sum_j omega_j (u_j - u_i) . grad W_ij         (eq. 5)
* :func:`divergence_plus`  D+{u}_i = sum_j omega_j (u_j + u_i) . grad W_ij
* :func:`laplacian_brookshaw` L{p}_i = sum_j omega_j 2 (p_i - p_j) (r_ij . grad W_ij)/|r_ij|^2
  (Brookshaw 1985; applied component-wise to a velocity it is Morris' viscous operator).

G+ and D- are adjoint for any particle set, truncated supports included:
``sum_i omega_i p_i D-{u}_i = -sum_i omega_i u_i . G+{p}_i`` (likewise G- and D+).
The same operators as sparse matrices are built in :mod:`isph_teach.pressure.matrices`.
"""
import numpy as np
from numba import njit, prange

from ..jit import BLOCKS, JIT_FLAGS, PARALLEL_JIT_FLAGS, work_blocks


@njit(**PARALLEL_JIT_FLAGS)
def _gradient(start, nbr, rx, ry, f, vol, p, sign):
    n = len(start) - 1
    gx = np.zeros(n)
    gy = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            sx = 0.0
            sy = 0.0
            for k in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                j = np.uint64(nbr[k])
                c = vol[j] * (p[j] + sign * p[i]) * f[k]
                sx += c * rx[k]
                sy += c * ry[k]
            gx[i] = sx
            gy[i] = sy
    return gx, gy


@njit(**PARALLEL_JIT_FLAGS)
def _divergence(start, nbr, rx, ry, f, vol, ux, uy, sign, include):
    n = len(start) - 1
    d = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            s = 0.0
            for k in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                j = np.uint64(nbr[k])
                if not include[j]:
                    continue
                s += vol[j] * f[k] * ((ux[j] + sign * ux[i]) * rx[k] + (uy[j] + sign * uy[i]) * ry[k])
            d[i] = s
    return d


@njit(**PARALLEL_JIT_FLAGS)
def _laplacian(start, nbr, f, vol, p, include):
    # r_ij . grad W_ij / |r_ij|^2 = W'(r)/r = f
    n = len(start) - 1
    out = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            s = 0.0
            for k in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                j = np.uint64(nbr[k])
                if include[j]:
                    s += 2.0 * vol[j] * (p[i] - p[j]) * f[k]
            out[i] = s
    return out


def gradient_plus(pairs, vol, p):
    """G+{p}_i = sum_j omega_j (p_j + p_i) grad W_ij (eq. 4); returns (gx, gy)."""
    return _gradient(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, p, 1.0)


def gradient_minus(pairs, vol, p):
    """G-{p}_i = sum_j omega_j (p_j - p_i) grad W_ij; returns (gx, gy)."""
    return _gradient(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, p, -1.0)


def divergence_minus(pairs, vol, ux, uy, include=None):
    """D-{u}_i = sum_j omega_j (u_j - u_i) . grad W_ij (eq. 5); ``include`` limits j."""
    if include is None:
        include = np.ones(pairs.n, np.bool_)
    return _divergence(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, ux, uy, -1.0,
                       include)


def divergence_plus(pairs, vol, ux, uy):
    """D+{u}_i = sum_j omega_j (u_j + u_i) . grad W_ij."""
    return _divergence(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, ux, uy, 1.0,
                       np.ones(pairs.n, np.bool_))


def laplacian_brookshaw(pairs, vol, p, include=None):
    """L{p}_i = sum_j omega_j 2 (p_i - p_j) (r_ij . grad W_ij) / |r_ij|^2 (Brookshaw 1985).

    ``include`` (boolean per particle) limits the sum to some neighbours; default all.
    """
    if include is None:
        include = np.ones(pairs.n, np.bool_)
    return _laplacian(pairs.start, pairs.nbr, pairs.f, vol, p, include)


def laplacian_morris(pairs, vol, ux, uy, include=None):
    """Morris (1996) viscous Laplacian: the Brookshaw form applied to each velocity component.

    With fixed walls at rest, including wall neighbours (velocity 0) gives no-slip;
    excluding them (``include`` = fluid only) gives free slip.
    """
    return (laplacian_brookshaw(pairs, vol, ux, include),
            laplacian_brookshaw(pairs, vol, uy, include))


@njit(**JIT_FLAGS)
def reference_velocity(p_i, p_j, rho):
    """Eq. (9): u~_ij = sqrt((|p_i| + |p_j|) / (2 rho)), the velocity scale of eq. (8)."""
    return np.sqrt((abs(p_i) + abs(p_j)) / (2.0 * rho))


@njit(**JIT_FLAGS)
def velocity_projection(dux, duy, rx, ry):
    """Eq. (10): pi_ij = (u_j - u_i) . r_ji / |r_ij|^2 with (dux, duy) = u_j - u_i and
    (rx, ry) = r_ij = -r_ji; negative for a pair that separates, positive when it closes."""
    r2 = rx * rx + ry * ry
    return -(dux * rx + duy * ry) / r2


@njit(**PARALLEL_JIT_FLAGS)
def _delta_momentum(start, nbr, rx, ry, f, vol, ux, uy, p, rho, alpha_sigma):
    n = len(start) - 1
    ax = np.zeros(n)
    ay = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            sx = 0.0
            sy = 0.0
            for k in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                j = np.uint64(nbr[k])
                pij = velocity_projection(ux[j] - ux[i], uy[j] - uy[i], rx[k], ry[k])
                uref = reference_velocity(p[i], p[j], rho)
                c = vol[j] * uref * pij * f[k]
                sx += c * rx[k]
                sy += c * ry[k]
            ax[i] = alpha_sigma * sx
            ay[i] = alpha_sigma * sy
    return ax, ay


def delta_momentum(pairs, vol, ux, uy, p, rho, alpha, sigma):
    """Diffusive acceleration of delta-ISPH, eqs. (8)-(10) (an acceleration: multiply by dt),
    with :func:`reference_velocity` (eq. 9) and :func:`velocity_projection` (eq. 10):

    a_i = alpha sigma sum_j omega_j u~_ij pi_ij grad W_ij,
    u~_ij = sqrt((|p_i| + |p_j|) / (2 rho)),  pi_ij = (u_j - u_i) . r_ji / |r_ij|^2.
    """
    return _delta_momentum(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol,
                           ux, uy, p, rho, alpha * sigma)


@njit(**PARALLEL_JIT_FLAGS)
def _moment_matrix(start, rx, ry, f, vol_nbr):
    # B_i = sum_j omega_j grad W_ij (x) r_ji = -sum_j omega_j f r_ij (x) r_ij; returns B^-1
    n = len(start) - 1
    out = np.zeros((n, 4))
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            b11 = 0.0
            b12 = 0.0
            b22 = 0.0
            for k in range(start[i], start[i + 1]):
                c = -vol_nbr[k] * f[k]
                b11 += c * rx[k] * rx[k]
                b12 += c * rx[k] * ry[k]
                b22 += c * ry[k] * ry[k]
            det = b11 * b22 - b12 * b12
            if det > 0.1:  # well-posed support; otherwise keep the plain operator
                out[i, 0] = b22 / det
                out[i, 1] = -b12 / det
                out[i, 2] = -b12 / det
                out[i, 3] = b11 / det
            else:
                out[i, 0] = 1.0
                out[i, 3] = 1.0
    return out


def renormalisation_matrices(pairs, vol):
    """Per particle the inverse of B_i = sum_j omega_j grad W_ij (x) r_ji (rows: L11 L12 L21 L22).

    Multiplying G- by it makes the gradient exact for linear fields on any particle set
    (Randles & Libersky 1996); where the support is nearly empty (det B <= 0.1) it is I.
    """
    return _moment_matrix(pairs.start, pairs.rx, pairs.ry, pairs.f, vol[pairs.nbr])


def gradient_minus_renormalised(pairs, vol, p, L=None):
    """L_i G-_i p: the G- gradient made exact for linear fields (L from
    :func:`renormalisation_matrices`, computed here when not given)."""
    if L is None:
        L = renormalisation_matrices(pairs, vol)
    gx, gy = gradient_minus(pairs, vol, p)
    return L[:, 0] * gx + L[:, 1] * gy, L[:, 2] * gx + L[:, 3] * gy


@njit(**PARALLEL_JIT_FLAGS)
def _shepard(start, nbr, w, vol, p, w0, include):
    n = len(start) - 1
    out = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            num = vol[i] * w0 * p[i]
            den = vol[i] * w0
            for k in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                j = np.uint64(nbr[k])
                if include[j]:
                    num += vol[j] * w[k] * p[j]
                    den += vol[j] * w[k]
            out[i] = num / den
    return out


def shepard_average(pairs, vol, p, w0, include):
    """Shepard-normalised kernel average sum_j omega_j p_j W_ij / sum_j omega_j W_ij.

    The sum includes i itself (weight ``w0 = W(0)``) and the neighbours flagged in
    ``include`` (a boolean array over all particles).
    """
    return _shepard(pairs.start, pairs.nbr, pairs.w, vol, p, w0, include)


@njit(**PARALLEL_JIT_FLAGS)
def _kernel_sum(start, nbr, w, vol, w0, include):
    n = len(start) - 1
    out = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            s = vol[i] * w0
            for k in range(start[i], start[i + 1]):
                if include[nbr[k]]:
                    s += vol[nbr[k]] * w[k]
            out[i] = s
    return out


def kernel_sum(pairs, vol, w0, include):
    """C_i = sum_j omega_j W_ij (i included): 1 inside the fluid, about 0.5 at a free surface."""
    return _kernel_sum(pairs.start, pairs.nbr, pairs.w, vol, w0, include)


@njit(**PARALLEL_JIT_FLAGS)
def _position_divergence(start, nbr, rx, ry, f, vol):
    n = len(start) - 1
    out = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            s = 0.0
            for k in range(start[i], start[i + 1]):
                s -= vol[nbr[k]] * f[k] * (rx[k] * rx[k] + ry[k] * ry[k])
            out[i] = s
    return out


def position_divergence(pairs, vol):
    """div r_i = -sum_j omega_j r_ij . grad W_ij: 2 in a full 2D support, smaller near a surface."""
    return _position_divergence(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol)
