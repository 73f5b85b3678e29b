r"""Direct numba assembly of the D-G+ pressure system (fast path of :mod:`isph_teach.pressure.system`).

Row i of the matrix is a two-hop sum over k in N(i) + {i} and l in N(k) + {k}. With the
operator-matrix entries of :mod:`isph_teach.pressure.matrices` (per pair :math:`\mathbf w_{ij} =
\omega_j \nabla W_{ij}`, diagonal :math:`\mathbf C_i = \sum_j \mathbf w_{ij}`), the three
terms are

* :math:`D^-\{M_f G^+\}`: :math:`G^-(i,k)\, m_k\, G^+(k,l)` (m_k = 1 for fluid, the fluid
  mask: G+ corrects only the fluid's velocity);
* the delta term, :math:`-\delta\, G^+(i,k)\, R_k\, G^-(k,l)` (R_k: renormalisation or
  identity) and :math:`+\delta L(i,k)` (Brookshaw L: :math:`-2\omega_k F_{ik}` off the
  diagonal).

Off the diagonal in l, :math:`G^+(k,l) = G^-(k,l) = \mathbf w_{kl}`, so the first two terms
share one inner loop: ``acc[l] += (a1 - delta R_k^T a2) . w_kl`` with a1 = m_k G^-(i,k),
a2 = G^+(i,k); at l = k, :math:`G^\pm(k,k) = \pm\mathbf C_k` gives
``acc[k] += (a1 + delta R_k^T a2) . C_k``. One inner loop per (i, k) instead of two.

Rows are computed in parallel (``prange`` over blocks of rows of about equal work, each
block with its own dense scratch row), in two passes: the first counts the distinct columns of every row,
the second fills them; each row is computed by one thread in a fixed order, so the result
does not depend on the number of threads. Rows that are not solved (``fixed``) become
identity rows and their columns are dropped; wall rows come from
:func:`isph_teach.pressure.wall_rows.wall_pressure_rows` and are merged in. The result equals the
product form of :func:`isph_teach.pressure.system.assemble` to rounding (tested).
"""
import numpy as np
from numba import njit, prange

from ..jit import BLOCKS, JIT_FLAGS, PARALLEL_JIT_FLAGS, work_blocks


@njit(**JIT_FLAGS)
def _row(i, start, nbr, wx, wy, wl, cx, cy, corrected, delta, renorm, fill, acc, mark,
         cols):
    """Accumulate row i in ``acc`` (dense scratch, all zero on entry); return the number
    of distinct columns (listed in ``cols``). With ``fill`` False only the pattern is
    built. The caller reads and re-zeroes ``acc`` at those columns.

    One flat loop over the middle particle k (the neighbours of i, then k = i itself),
    with the inner loop over N(k) written out in it (a helper function per hop, inlined by
    numba, was 4x slower: data/bench/README.md)."""
    m = 0
    lap_ii = 0.0
    a0 = start[i]
    na = start[i + 1] - a0
    for q in range(na + 1):
        if q < na:
            # off the diagonal G-(i,k) = G+(i,k) = w_ik; L(i,k) = -2 omega_k F_ik
            a = a0 + q
            k = nbr[a]
            gmx = wx[a]
            gmy = wy[a]
            gpx = wx[a]
            gpy = wy[a]
            lap = -2.0 * wl[a]
            lap_ii += 2.0 * wl[a]
        else:
            # k = i: G-(i,i) = -C_i, G+(i,i) = +C_i
            k = i
            gmx = -cx[i]
            gmy = -cy[i]
            gpx = cx[i]
            gpy = cy[i]
            lap = lap_ii
        use1 = corrected[k]
        if not use1 and delta == 0.0:
            continue
        a1x = gmx if use1 else 0.0
        a1y = gmy if use1 else 0.0
        # R_k^T G+(i,k)
        a2x = renorm[k, 0] * gpx + renorm[k, 2] * gpy
        a2y = renorm[k, 1] * gpx + renorm[k, 3] * gpy
        offx = a1x - delta * a2x
        offy = a1y - delta * a2y
        # the first visit of l in row i makes it a column (acc[l] is already zero: the
        # caller re-zeroes acc after each row, see _rows_pass); unsigned indices: numba
        # then skips the negative-index fix-up on each access
        for b in range(np.uint64(start[k]), np.uint64(start[k + 1])):
            l = np.uint64(nbr[b])
            if mark[l] != i:
                cols[m] = l
                m += 1
                mark[l] = i
            if fill:
                acc[l] += offx * wx[b] + offy * wy[b]
        if mark[k] != i:
            cols[m] = k
            m += 1
            mark[k] = i
        if fill:
            acc[k] += (a1x + delta * a2x) * cx[k] + (a1y + delta * a2y) * cy[k] + delta * lap
    return m


@njit(**PARALLEL_JIT_FLAGS)
def pair_weights(start, nbr, rx, ry, f, vol, wx, wy, wl):
    """Per pair w = omega_j grad W (x, y) and omega_j F, written to wx, wy, wl (at least
    one entry per pair); per particle C = sum_j w, returned."""
    n = len(start) - 1
    cx = np.zeros(n)
    cy = np.zeros(n)
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for i in range(blocks[b], blocks[b + 1]):
            sx = 0.0
            sy = 0.0
            for a in range(start[i], start[i + 1]):
                c = vol[nbr[a]] * f[a]
                wl[a] = c
                wx[a] = c * rx[a]
                wy[a] = c * ry[a]
                sx += wx[a]
                sy += wy[a]
            cx[i] = sx
            cy[i] = sy
    return cx, cy


@njit(**JIT_FLAGS)
def _row_blocks(start, solve_rows, fixed, wptr, nblocks):
    """Bounds of ``nblocks`` contiguous row blocks of about equal work. A solved row costs
    about (neighbours + 1)^2 (the two hops), a wall row its entries + 1, a fixed row 1; the
    fluid rows come first, so equal numbers of rows would give one thread most of the work.
    (:func:`isph_teach.jit.work_blocks` on these costs, less the one it adds per row.)"""
    n = len(start) - 1
    extra = np.zeros(n + 1, np.int64)
    for i in range(n):
        if fixed[i]:
            w = 0
        elif solve_rows[i]:
            w = (start[i + 1] - start[i] + 1) ** 2 - 1
        else:
            w = wptr[i + 1] - wptr[i]
        extra[i + 1] = extra[i] + w
    return work_blocks(extra, nblocks)


@njit(**PARALLEL_JIT_FLAGS)
def _rows_pass(fill, bounds, start, nbr, wx, wy, wl, cx, cy, corrected, solve_rows, fixed,
               delta, renorm, wptr, wcols, wvals, slot, lengths, indices, data):
    """Row i's length goes to ``lengths[i]``; with ``fill``, its entries to
    ``indices/data[slot[i]:slot[i+1]]`` (as many as fit: a longer row is cut short, its
    full length still recorded, so the caller sees the overflow)."""
    n = len(start) - 1
    # contiguous blocks of rows of equal work (:func:`_row_blocks`), each with its own
    # scratch row; numba gives each thread an equal number of blocks
    for blk in prange(len(bounds) - 1):
        acc = np.zeros(n)
        mark = np.full(n, -1, np.int64)
        cols = np.empty(n, np.int64)
        for i in range(bounds[blk], bounds[blk + 1]):
            p = slot[i] if fill else 0
            cap = slot[i + 1] - p if fill else 0
            c = 0
            if fixed[i]:
                if fill and cap > 0:
                    indices[p] = i
                    data[p] = 1.0
                c = 1
            elif solve_rows[i]:
                m = _row(i, start, nbr, wx, wy, wl, cx, cy, corrected, delta, renorm, fill,
                         acc, mark, cols)
                for q in range(m):
                    col = cols[q]
                    if not fixed[col]:
                        if fill and c < cap:
                            indices[p + c] = col
                            data[p + c] = -acc[col]
                        c += 1
                    acc[col] = 0.0
            else:
                for q in range(wptr[i], wptr[i + 1]):
                    if not fixed[wcols[q]]:
                        if fill and c < cap:
                            indices[p + c] = wcols[q]
                            data[p + c] = wvals[q]
                        c += 1
            lengths[i] = c


@njit(**JIT_FLAGS)
def _compact(slot, lengths, indptr, indices, data):
    """Pack the rows from their slots to ``indptr`` in place: serial and in increasing
    order, which is safe because indptr[i] <= slot[i] (every row fits its slot)."""
    n = len(lengths)
    for i in range(n):
        src = slot[i]
        dst = indptr[i]
        if src == dst:
            continue
        for q in range(lengths[i]):
            indices[dst + q] = indices[src + q]
            data[dst + q] = data[src + q]


@njit(**JIT_FLAGS)
def _offsets(lengths, extra):
    out = np.zeros(len(lengths) + 1, np.int64)
    for i in range(len(lengths)):
        out[i + 1] = out[i] + lengths[i] + extra
    if out[-1] >= 2 ** 31:
        raise ValueError("pressure system too large for 32-bit indices; lower the resolution")
    return out


SLACK = 8   # spare entries per row when the previous step's row lengths are the hint


@njit(**JIT_FLAGS)
def assemble_dg_csr(start, nbr, rx, ry, f, vol, corrected, solve_rows, fixed, delta, renorm,
                    wrows, wcols, wvals, nblocks, hint, pair_buf, index_buf, data_buf):
    """CSR (indptr, indices, data) of the full D-G+ system, rows negated (see ppe.py).

    ``nblocks``: parallel work items (a few per thread; any value >= 1 gives the same
    result). ``hint``: the row lengths of a previous, similar system (e.g. the last time
    step), or an empty array. With a hint each row is computed once, into a slot of the
    hinted length + SLACK, and the slots are then packed; without one (or when a row
    outgrew its slot) the rows are computed twice, to count and to fill. Either way the
    matrix is the same. Indices are int32, as scipy keeps them (the product is
    memory-bound).

    ``pair_buf`` (3 x number of pairs, float64), ``index_buf`` (int32) and ``data_buf``
    (float64): scratch kept by the caller from one assembly to the next (see
    :class:`Scratch`), or empty arrays. With a hint and buffers of at least
    ``sum(hint) + SLACK n`` entries, the returned indices and data are the leading parts of
    ``index_buf`` and ``data_buf`` (no new memory, which saves the page faults of a fresh matrix every step); otherwise they
    are new arrays."""
    n = len(start) - 1
    npair = len(nbr)
    if pair_buf.shape[0] >= 3 and pair_buf.shape[1] >= npair:
        wx, wy, wl = pair_buf[0, :npair], pair_buf[1, :npair], pair_buf[2, :npair]
    else:
        wx, wy, wl = np.empty(npair), np.empty(npair), np.empty(npair)
    cx, cy = pair_weights(start, nbr, rx, ry, f, vol, wx, wy, wl)
    # wall rows (COO, grouped by row) -> row pointer
    wptr = np.zeros(n + 1, np.int64)
    for q in range(len(wrows)):
        wptr[wrows[q] + 1] += 1
    for i in range(n):
        wptr[i + 1] += wptr[i]
    lengths = np.zeros(n, np.int64)
    bounds = _row_blocks(start, solve_rows, fixed, wptr, nblocks)
    if len(hint) == n:
        slot = _offsets(hint, SLACK)
        if len(index_buf) >= slot[n] and len(data_buf) >= slot[n]:
            ind, dat = index_buf, data_buf
        else:
            ind, dat = np.empty(slot[n], np.int32), np.empty(slot[n])
        _rows_pass(True, bounds, start, nbr, wx, wy, wl, cx, cy, corrected, solve_rows,
                   fixed, delta, renorm, wptr, wcols, wvals, slot, lengths, ind, dat)
        fits = True
        for i in range(n):
            if lengths[i] > slot[i + 1] - slot[i]:
                fits = False
                break
        if fits:
            indptr = _offsets(lengths, 0)
            _compact(slot, lengths, indptr, ind, dat)
            return indptr.astype(np.int32), ind[:indptr[n]], dat[:indptr[n]], lengths
    _rows_pass(False, bounds, start, nbr, wx, wy, wl, cx, cy, corrected, solve_rows, fixed,
               delta, renorm, wptr, wcols, wvals, np.zeros(1, np.int64), lengths,
               np.empty(0, np.int32), np.empty(0))
    indptr = _offsets(lengths, 0)
    indices = np.empty(indptr[n], np.int32)
    data = np.empty(indptr[n])
    _rows_pass(True, bounds, start, nbr, wx, wy, wl, cx, cy, corrected, solve_rows, fixed,
               delta, renorm, wptr, wcols, wvals, indptr, lengths, indices, data)
    return indptr.astype(np.int32), indices, data, lengths


class Scratch:
    """Arrays kept from one assembly to the next (by the time loop's ``workspace``),
    grown by a quarter when too small. A matrix assembled with a Scratch lives in its
    arrays: it is valid until the next assembly with the same Scratch. Not pickled (a
    checkpoint restores an empty one)."""

    GROWTH = 1.25

    def __init__(self):
        self._arrays = {}

    def take(self, name, shape, dtype):
        """An array of at least ``shape`` (an int or (rows, columns)), uninitialised."""
        rows, cols = (1, int(shape)) if np.ndim(shape) == 0 else (int(shape[0]), int(shape[1]))
        a = self._arrays.get(name)
        if a is None or a.dtype != np.dtype(dtype) or a.shape[0] < rows or a.shape[1] < cols:
            a = np.empty((rows, int(cols * self.GROWTH) + 64), dtype)
            self._arrays[name] = a
        return a if np.ndim(shape) else a[0]

    def __getstate__(self):
        return {}

    def __setstate__(self, state):
        self._arrays = {}
