r"""The SPH operators of :mod:`isph_teach.sph.operators` as sparse (CSR) matrices.

Row i of every matrix holds the neighbours of i (the order of the pair list) followed by
the diagonal entry. With ``c_ij = omega_j W'(r_ij)/r_ij`` and ``grad W_ij = c_ij r_ij / omega_j``:

* ``G+_x``: off-diagonal ``omega_j (grad W_ij)_x``, diagonal ``+sum_j omega_j (grad W_ij)_x``;
* ``G-_x``: the same off-diagonal, diagonal ``-sum_j omega_j (grad W_ij)_x``;
* the divergences are row sums of components: ``D- = [G-_x, G-_y]``, ``D+ = [G+_x, G+_y]``;
* ``L`` (Brookshaw): off-diagonal ``-2 omega_j f_ij``, diagonal ``+2 sum_j omega_j f_ij``.

The CSR arrays are filled by numba; scipy only wraps them.
"""
import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from ..jit import BLOCKS, PARALLEL_JIT_FLAGS, work_blocks


@njit(**PARALLEL_JIT_FLAGS)
def _fill_rows(start, nbr, rx, ry, f, vol, indptr, indices, gx, gy, lap, dgx, dgy, dlap):
    n = len(start) - 1
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            base = indptr[i]
            sx = 0.0
            sy = 0.0
            sl = 0.0
            m = 0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                c = vol[j] * f[k]
                indices[base + m] = j
                gx[base + m] = c * rx[k]
                gy[base + m] = c * ry[k]
                lap[base + m] = -2.0 * c
                sx += c * rx[k]
                sy += c * ry[k]
                sl += 2.0 * c
                m += 1
            indices[base + m] = i
            dgx[i] = sx
            dgy[i] = sy
            dlap[i] = sl


class OperatorMatrices:
    """G+, G- (x and y) and the Brookshaw Laplacian of one configuration as CSR matrices."""

    def __init__(self, pairs, vol):
        n = pairs.n
        indptr = pairs.start + np.arange(n + 1)
        nnz = int(indptr[-1])
        indices = np.empty(nnz, np.int64)
        gx = np.empty(nnz)
        gy = np.empty(nnz)
        lap = np.empty(nnz)
        dgx = np.empty(n)
        dgy = np.empty(n)
        dlap = np.empty(n)
        _fill_rows(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol,
                   indptr, indices, gx, gy, lap, dgx, dgy, dlap)
        diag_pos = indptr[1:] - 1
        self.n = n

        def make(data, diag):
            d = data.copy()
            d[diag_pos] = diag
            return sp.csr_matrix((d, indices, indptr), shape=(n, n))

        self.gx_plus = make(gx, dgx)
        self.gy_plus = make(gy, dgy)
        self.gx_minus = make(gx, -dgx)
        self.gy_minus = make(gy, -dgy)
        self.laplacian = make(lap, dlap)

    def d_minus_g_plus(self, corrected):
        """D-{ mask * G+{p} }: ``corrected`` flags the particles whose velocity G+ corrects."""
        m = sp.diags(corrected.astype(np.float64))
        return self.gx_minus @ (m @ self.gx_plus) + self.gy_minus @ (m @ self.gy_plus)

    def d_plus_g_minus(self, gx_minus=None, gy_minus=None):
        """D+{G-{p}}, optionally with a renormalised G- given as its two component matrices."""
        gx = self.gx_minus if gx_minus is None else gx_minus
        gy = self.gy_minus if gy_minus is None else gy_minus
        return self.gx_plus @ gx + self.gy_plus @ gy
