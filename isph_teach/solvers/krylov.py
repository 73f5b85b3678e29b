r"""Preconditioned CG and BiCGSTAB compiled with numba (Jacobi, two-level or none).

The same algorithms as scipy's (Hestenes & Stiefel 1952; van der Vorst 1992), with the
whole iteration in compiled code: no Python per iteration, no callback. They solve

.. math:: (A + s\,\mathbf 1 \mathbf 1^T / n)\, x = b

with ``s = 0`` normally and ``s > 0`` for the mean gauge of a closed box (see
:func:`isph_teach.solvers.linear.solve_linear`). Stopping test: the recurrence residual
``||r_k|| / ||b|| <= rtol``; the history holds that recurrence residual per iteration (the
caller recomputes the true final residual). BiCGSTAB is right-preconditioned, so its
residual is that of the unpreconditioned system.

Threads: the sparse products (most of the time) run over row blocks in parallel; every
row is one thread's sum in a fixed order, and the dot products are serial, so iterates are
the same bit for bit whatever the number of threads (:mod:`isph_teach.jit`).
"""
import numpy as np
from numba import njit, prange

from ..jit import BLOCKS, JIT_FLAGS, PARALLEL_JIT_FLAGS, work_blocks
from .two_level import apply as precondition


@njit(**JIT_FLAGS)
def _gauge_shift(s, x):
    """(s / n) sum(x): the gauge term s 1 1^T x / n of the product (0 without a gauge)."""
    shift = 0.0
    if s != 0.0:
        for i in range(len(x)):
            shift += x[i]
        shift *= s / len(x)
    return shift


@njit(**PARALLEL_JIT_FLAGS)
def _product(row_start, row_end, cols, data, shift, x, out, bounds):
    """out = A x + shift, row r of A being ``data[row_start[r]:row_end[r]]`` in the columns
    ``cols[...]`` (a CSR matrix: row_start = indptr[:-1], row_end = indptr[1:]; or the rows
    of :func:`reduced_system`). Row blocks of about equal numbers of entries (``bounds``,
    :func:`isph_teach.jit.work_blocks`) run in parallel; each row is summed by one thread in
    the order of its entries, so ``out`` does not depend on the number of threads."""
    for b in prange(len(bounds) - 1):
        for i in range(bounds[b], bounds[b + 1]):
            acc = 0.0
            for k in range(row_start[i], row_end[i]):
                acc += data[k] * x[cols[k]]
            out[i] = acc + shift


@njit(**JIT_FLAGS)
def _matvec(row_start, row_end, cols, data, s, x, out, bounds):
    """out = (A + s 1 1^T / n) x."""
    _product(row_start, row_end, cols, data, _gauge_shift(s, x), x, out, bounds)


@njit(**JIT_FLAGS)
def _product_dots(row_start, row_end, cols, data, s, x, out, w, bounds, fused):
    """out = (A + s 1 1^T / n) x and (out . out, out . w). ``fused`` (for one thread): in a
    single serial pass, the dots riding along with the product; otherwise the parallel
    product, then the dots in a serial pass. The sums are the same, in the same order,
    either way."""
    if not fused:
        _matvec(row_start, row_end, cols, data, s, x, out, bounds)
        return _dot2(out, out, w)
    shift = _gauge_shift(s, x)
    oo = 0.0
    ow = 0.0
    for i in range(len(out)):
        acc = 0.0
        for k in range(row_start[i], row_end[i]):
            acc += data[k] * x[cols[k]]
        o = acc + shift
        out[i] = o
        oo += o * o
        ow += o * w[i]
    return oo, ow


@njit(**JIT_FLAGS)
def product_blocks(row_start, row_end):
    """Row blocks of about equal numbers of entries for :func:`_product`."""
    m = len(row_start)
    offsets = np.empty(m + 1, np.int64)
    for r in range(m):
        offsets[r] = np.int64(row_start[r])
    offsets[m] = np.int64(row_end[m - 1]) if m else 0
    return work_blocks(offsets, BLOCKS)


@njit(**PARALLEL_JIT_FLAGS)
def _remap(indptr, indices, rows, number, cols, bounds, bad):
    """cols[k] = number[indices[k]] over the entries of the kept ``rows``; bad[block] is set
    when a kept row has an entry in a left-out column."""
    for b in prange(len(bounds) - 1):
        for r in range(bounds[b], bounds[b + 1]):
            i = rows[r]
            for k in range(indptr[i], indptr[i + 1]):
                c = number[indices[k]]
                if c < 0:
                    bad[b] = True
                    c = 0
                cols[k] = c


@njit(**JIT_FLAGS)
def reduced_system(indptr, indices, b, x0, s, agg, coarse, cols):
    """The system without the rows of known zeros. A row i whose only entry is on the
    diagonal, with b_i = 0 and x0_i = 0 (the pressure systems' p = 0 rows), and outside
    every aggregate of the coarse correction (``agg[i] < 0``, or no ``coarse`` one), has
    r_i = 0, hence a zero i-th component in every vector that CG and BiCGSTAB form: x_i = 0
    throughout. When no other row has an entry in column i, it is left out; the iterates
    of the rest, and every dot product, are then the same bit for bit (only exact zeros are
    dropped from the sums). Not done with a gauge (``s`` != 0, whose term couples every
    row).

    Returns (rows, row_start, row_end, ok): the kept rows (original numbers), their entries
    in ``data``/``cols``, and ok False when a kept row has an entry in a left-out column
    (then nothing may be left out). ``cols`` (len = entries; uint16 or uint32) receives the
    renumbered columns."""
    n = len(indptr) - 1
    number = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        single = indptr[i + 1] - indptr[i] == 1 and indices[indptr[i]] == i
        outside = not coarse or agg[i] < 0
        if s == 0.0 and single and outside and b[i] == 0.0 and x0[i] == 0.0:
            number[i] = -1
        else:
            number[i] = m
            m += 1
    rows = np.empty(m, np.int64)
    # unsigned, as the CSR arrays are viewed: numba then skips the negative-index fix-up
    # on every data[k], cols[k] of a product
    row_start = np.empty(m, np.uint32)
    row_end = np.empty(m, np.uint32)
    for i in range(n):
        r = number[i]
        if r >= 0:
            rows[r] = i
            row_start[r] = indptr[i]
            row_end[r] = indptr[i + 1]
    bounds = product_blocks(row_start, row_end)
    bad = np.zeros(len(bounds), np.bool_)
    _remap(indptr, indices, rows, number, cols, bounds, bad)
    return rows, row_start, row_end, not bad.any()


@njit(**JIT_FLAGS)
def _dot(a, b):
    acc = 0.0
    for i in range(len(a)):
        acc += a[i] * b[i]
    return acc


@njit(**JIT_FLAGS)
def _dot2(a, b, c):
    """(a . b, a . c) in one pass (each the same sum, in the same order, as :func:`_dot`)."""
    ab = 0.0
    ac = 0.0
    for i in range(len(a)):
        ab += a[i] * b[i]
        ac += a[i] * c[i]
    return ab, ac


@njit(**JIT_FLAGS)
def residual(row_start, row_end, cols, data, s, b, x, work):
    """r = b - (A + s 1 1^T / n) x (``work`` is scratch; the matrix as in :func:`_product`)."""
    _matvec(row_start, row_end, cols, data, s, x, work, product_blocks(row_start, row_end))
    return b - work


@njit(**JIT_FLAGS)
def pcg(row_start, row_end, cols, data, s, b, x, inv_diag, agg, cinv, rtol, maxiter,
        history, fused=False):
    """Preconditioned CG; x is updated in place. The preconditioner is
    :func:`isph_teach.solvers.two_level.apply` (``cinv`` of size 0: Jacobi with ``inv_diag``).
    ``fused``: the product serial with its dot riding along (:func:`_product_dots`).
    Returns (iterations, status): status 0 converged, 1 maxiter reached, 2 breakdown
    (p.Ap <= 0: not SPD)."""
    n = len(b)
    bounds = product_blocks(row_start, row_end)
    ap = np.empty(n)
    rc = np.zeros(cinv.shape[0])
    ec = np.zeros(cinv.shape[0])
    r = residual(row_start, row_end, cols, data, s, b, x, ap)
    bnorm = np.sqrt(_dot(b, b))
    z = np.empty(n)
    precondition(inv_diag, agg, cinv, r, z, rc, ec)
    p = z.copy()
    rz = _dot(r, z)
    if np.sqrt(_dot(r, r)) <= rtol * bnorm:
        return 0, 0
    for it in range(1, maxiter + 1):
        _, pap = _product_dots(row_start, row_end, cols, data, s, p, ap, p, bounds, fused)
        if pap <= 0.0:
            return it - 1, 2
        alpha = rz / pap
        for i in range(n):
            x[i] += alpha * p[i]
            r[i] -= alpha * ap[i]
        rn = np.sqrt(_dot(r, r)) / bnorm
        history[it - 1] = rn
        if rn <= rtol:
            return it, 0
        precondition(inv_diag, agg, cinv, r, z, rc, ec)
        rz_new = _dot(r, z)
        beta = rz_new / rz
        rz = rz_new
        for i in range(n):
            p[i] = z[i] + beta * p[i]
    return maxiter, 1


@njit(**JIT_FLAGS)
def pbicgstab(row_start, row_end, cols, data, s, b, x, inv_diag, agg, cinv, rtol, maxiter,
              history, fused=False):
    """Right-preconditioned BiCGSTAB (preconditioner as in :func:`pcg`); x is updated in
    place. Returns (iterations, status): 0 converged, 1 maxiter reached, 2 breakdown (rho
    or omega vanished). The dot products are serial and ride along with the passes that
    produce their vectors (each update with its norm; each product with its dots on one
    thread, ``fused``: :func:`_product_dots`), the products run in parallel on more."""
    n = len(b)
    bounds = product_blocks(row_start, row_end)
    v = np.zeros(n)
    p = np.zeros(n)
    t = np.empty(n)
    sv = np.empty(n)
    phat = np.empty(n)
    shat = np.empty(n)
    rc = np.zeros(cinv.shape[0])
    ec = np.zeros(cinv.shape[0])
    r = residual(row_start, row_end, cols, data, s, b, x, t)
    bnorm = np.sqrt(_dot(b, b))
    rr = _dot(r, r)
    if np.sqrt(rr) <= rtol * bnorm:
        return 0, 0
    rhat = r.copy()
    rho = 1.0
    alpha = 1.0
    omega = 1.0
    rho_new = rr          # rhat . r, with rhat = r
    for it in range(1, maxiter + 1):
        if rho_new == 0.0:
            return it - 1, 2
        beta = (rho_new / rho) * (alpha / omega)
        for i in range(n):
            p[i] = r[i] + beta * (p[i] - omega * v[i])
        precondition(inv_diag, agg, cinv, p, phat, rc, ec)
        _, rv = _product_dots(row_start, row_end, cols, data, s, phat, v, rhat, bounds,
                              fused)
        if rv == 0.0:
            return it - 1, 2
        alpha = rho_new / rv
        ss = 0.0
        for i in range(n):
            sv[i] = r[i] - alpha * v[i]
            ss += sv[i] * sv[i]
        sn = np.sqrt(ss) / bnorm
        if sn <= rtol:
            for i in range(n):
                x[i] += alpha * phat[i]
                r[i] = sv[i]
            history[it - 1] = sn
            return it, 0
        precondition(inv_diag, agg, cinv, sv, shat, rc, ec)
        tt, tsv = _product_dots(row_start, row_end, cols, data, s, shat, t, sv, bounds,
                                fused)
        if tt == 0.0:
            return it - 1, 2
        omega = tsv / tt
        rho = rho_new
        rr = 0.0
        rho_new = 0.0
        for i in range(n):
            x[i] += alpha * phat[i] + omega * shat[i]
            r[i] = sv[i] - omega * t[i]
            rr += r[i] * r[i]
            rho_new += rhat[i] * r[i]
        rn = np.sqrt(rr) / bnorm
        history[it - 1] = rn
        if rn <= rtol:
            return it, 0
        if omega == 0.0:
            return it, 2
    return maxiter, 1
