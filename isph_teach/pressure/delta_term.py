r"""The delta term of delta-ISPH's pressure equation, eqs. (11)-(12), pair by pair.

.. math:: \psi_{ij} = 2\,(p_j - p_i)\,\frac{\mathbf r_{ji}}{|\mathbf r_{ij}|^2}
          - \bigl[G^-\{p\}_i + G^-\{p\}_j\bigr]                       \qquad (12)

and the diffusion :math:`\sum_j \omega_j\, \psi_{ij}\cdot\nabla W_{ij}` that eq. (11)
multiplies by :math:`\delta`. Summed over the pairs it is

.. math:: \sum_j \omega_j \psi_{ij}\cdot\nabla W_{ij} = L\{p\}_i - D^+\{G^-\{p\}\}_i,

a compact (Brookshaw) Laplacian minus a wide one (with :math:`\nabla W_{ij} = F_{ij}
\mathbf r_{ij}`, the first part of :math:`\psi_{ij}\cdot\nabla W_{ij}` is
:math:`2 (p_i - p_j) F_{ij}`, the second is :math:`-(G^-_i + G^-_j)\cdot\nabla W_{ij}`). For a
linear p with an exact G- the two cancel pair by pair, so the term acts only on what the
wide D-G+ stencil cannot see: the checkerboard. The pressure system uses the right-hand form
as matrices (:mod:`isph_teach.pressure.assembly`); these functions compute the left-hand
form, for the identity test and for lessons. G- is not renormalised, as in the paper.
"""
import numpy as np
from numba import njit, prange

from ..jit import BLOCKS, PARALLEL_JIT_FLAGS, work_blocks
from ..sph.operators import gradient_minus


@njit(**PARALLEL_JIT_FLAGS)
def _psi(start, nbr, rx, ry, p, gmx, gmy, psix, psiy):
    n = len(start) - 1
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                r2 = rx[k] * rx[k] + ry[k] * ry[k]
                # r_ji = -r_ij
                c = -2.0 * (p[j] - p[i]) / r2
                psix[k] = c * rx[k] - (gmx[i] + gmx[j])
                psiy[k] = c * ry[k] - (gmy[i] + gmy[j])


def psi(pairs, vol, p):
    """psi_ij of eq. (12) for every pair of ``pairs`` (the pair order of the pair list):
    two arrays (x, y components) of length ``pairs.n_pairs``."""
    gmx, gmy = gradient_minus(pairs, vol, p)
    psix = np.empty(pairs.n_pairs)
    psiy = np.empty(pairs.n_pairs)
    _psi(pairs.start, pairs.nbr, pairs.rx, pairs.ry, np.ascontiguousarray(p, np.float64),
         gmx, gmy, psix, psiy)
    return psix, psiy


@njit(**PARALLEL_JIT_FLAGS)
def _pair_sum(start, nbr, rx, ry, f, vol, psix, psiy):
    n = len(start) - 1
    out = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            s = 0.0
            for k in range(start[i], start[i + 1]):
                s += vol[nbr[k]] * f[k] * (psix[k] * rx[k] + psiy[k] * ry[k])
            out[i] = s
    return out


def delta_diffusion(pairs, vol, p):
    """sum_j omega_j psi_ij . grad W_ij per particle (the bracket of eq. 11 that delta
    multiplies), from psi_ij of :func:`psi`."""
    psix, psiy = psi(pairs, vol, p)
    return _pair_sum(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, psix, psiy)
