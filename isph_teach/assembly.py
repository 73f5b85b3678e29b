r"""Direct numba assembly of the D-G+ pressure system (fast path of :mod:`isph_teach.ppe`).

Row i of :math:`D^-\{M_f G^+\}` is the double sum over k in N(i) + {i} and l in N(k) + {k}
of :math:`G^-(i,k)\, m_k\, G^+(k,l)` (components summed), where the operator-matrix entries
are those of :mod:`isph_teach.matrices`; the delta term adds :math:`\delta L(i,k)` and
:math:`-\delta\, G^+(i,k)\, R_k\, G^-(k,l)` (R_k: renormalisation or identity). The row is
accumulated in a dense scratch array, two passes (count, fill), no sparse products. Rows
that are not solved (``fixed``) become identity rows and their columns are dropped; wall
rows come from :func:`isph_teach.walls.wall_pressure_rows` and are merged in.
The result equals the product form of :func:`isph_teach.ppe.assemble` to rounding
(tested).
"""
import numpy as np
from numba import njit

from .jit import JIT_FLAGS


@njit(**JIT_FLAGS)
def _row(i, start, nbr, rx, ry, f, vol, cx, cy, corrected, delta, renorm, acc, mark, cols,
         ncols):
    # term 1: D-{ m G+ }
    for a in range(start[i], start[i + 1] + 1):
        if a < start[i + 1]:
            k = nbr[a]
            c = vol[k] * f[a]
            gmx = c * rx[a]
            gmy = c * ry[a]
            gpx = gmx
            gpy = gmy
        else:
            k = i
            gmx = -cx[i]
            gmy = -cy[i]
            gpx = cx[i]
            gpy = cy[i]
        if corrected[k]:
            for b in range(start[k], start[k + 1] + 1):
                if b < start[k + 1]:
                    l = nbr[b]
                    cc = vol[l] * f[b]
                    bx = cc * rx[b]
                    by = cc * ry[b]
                else:
                    l = k
                    bx = cx[k]
                    by = cy[k]
                if mark[l] != i:
                    mark[l] = i
                    acc[l] = 0.0
                    cols[ncols] = l
                    ncols += 1
                acc[l] += gmx * bx + gmy * by
        if delta > 0.0:
            # term 3: + delta L(i,k)
            if k != i:
                lv = -2.0 * vol[k] * f[a]
            else:
                lv = 0.0
                for q in range(start[i], start[i + 1]):
                    lv += 2.0 * vol[nbr[q]] * f[q]
            if mark[k] != i:
                mark[k] = i
                acc[k] = 0.0
                cols[ncols] = k
                ncols += 1
            acc[k] += delta * lv
            # term 2: - delta G+(i,k) R_k G-(k,l)
            r11 = renorm[k, 0]
            r12 = renorm[k, 1]
            r21 = renorm[k, 2]
            r22 = renorm[k, 3]
            for b in range(start[k], start[k + 1] + 1):
                if b < start[k + 1]:
                    l = nbr[b]
                    cc = vol[l] * f[b]
                    bx = cc * rx[b]
                    by = cc * ry[b]
                else:
                    l = k
                    bx = -cx[k]
                    by = -cy[k]
                bbx = r11 * bx + r12 * by
                bby = r21 * bx + r22 * by
                if mark[l] != i:
                    mark[l] = i
                    acc[l] = 0.0
                    cols[ncols] = l
                    ncols += 1
                acc[l] -= delta * (gpx * bbx + gpy * bby)
    return ncols


@njit(**JIT_FLAGS)
def assemble_dg_csr(start, nbr, rx, ry, f, vol, corrected, solve_rows, fixed, delta, renorm,
                    wrows, wcols, wvals):
    """CSR (indptr, indices, data) of the full D-G+ system, rows negated (see ppe.py)."""
    n = len(start) - 1
    cx = np.zeros(n)
    cy = np.zeros(n)
    for i in range(n):
        for a in range(start[i], start[i + 1]):
            c = vol[nbr[a]] * f[a]
            cx[i] += c * rx[a]
            cy[i] += c * ry[a]
    # wall rows (COO, grouped by row) -> row pointer
    wptr = np.zeros(n + 1, np.int64)
    for q in range(len(wrows)):
        wptr[wrows[q] + 1] += 1
    for i in range(n):
        wptr[i + 1] += wptr[i]
    acc = np.zeros(n)
    mark = np.full(n, -1, np.int64)
    cols = np.empty(n, np.int64)
    counts = np.zeros(n + 1, np.int64)
    for i in range(n):
        if fixed[i]:
            counts[i + 1] = 1
        elif solve_rows[i]:
            m = _row(i, start, nbr, rx, ry, f, vol, cx, cy, corrected, delta, renorm, acc,
                     mark, cols, 0)
            c = 0
            for q in range(m):
                if not fixed[cols[q]]:
                    c += 1
            counts[i + 1] = c
        else:
            c = 0
            for q in range(wptr[i], wptr[i + 1]):
                if not fixed[wcols[q]]:
                    c += 1
            counts[i + 1] = c
    for i in range(n):
        counts[i + 1] += counts[i]
    nnz = counts[n]
    indices = np.empty(nnz, np.int64)
    data = np.empty(nnz)
    mark[:] = -1
    for i in range(n):
        p = counts[i]
        if fixed[i]:
            indices[p] = i
            data[p] = 1.0
        elif solve_rows[i]:
            m = _row(i, start, nbr, rx, ry, f, vol, cx, cy, corrected, delta, renorm, acc,
                     mark, cols, 0)
            for q in range(m):
                col = cols[q]
                if not fixed[col]:
                    indices[p] = col
                    data[p] = -acc[col]
                    p += 1
        else:
            for q in range(wptr[i], wptr[i + 1]):
                if not fixed[wcols[q]]:
                    indices[p] = wcols[q]
                    data[p] = wvals[q]
                    p += 1
    return counts, indices, data
