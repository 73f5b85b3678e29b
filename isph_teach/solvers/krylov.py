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

from ..jit import JIT_FLAGS, PARALLEL_JIT_FLAGS
from .two_level import apply as precondition

BLOCKS = 64   # row blocks of a product (parallel work items; any number gives the same result)


@njit(**JIT_FLAGS)
def _gauge_shift(s, x):
    """(s / n) sum(x): the gauge term s 1 1^T x / n of the product (0 without a gauge)."""
    shift = 0.0
    if s != 0.0:
        for i in range(len(x)):
            shift += x[i]
        shift *= s / len(x)
    return shift


@njit(**JIT_FLAGS)
def row_blocks(indptr, nblocks):
    """Bounds of ``nblocks`` contiguous row blocks holding about equal numbers of entries
    (a product's work; the rows of fixed particles hold one entry, fluid rows about 85)."""
    n = len(indptr) - 1
    nblocks = max(min(nblocks, n), 1)
    bounds = np.empty(nblocks + 1, np.int64)
    bounds[0] = 0
    nnz = indptr[n]
    i = 0
    for b in range(1, nblocks):
        target = (nnz * b) // nblocks
        while i < n and indptr[i] < target:
            i += 1
        bounds[b] = i
    bounds[nblocks] = n
    return bounds


@njit(**PARALLEL_JIT_FLAGS)
def _product(indptr, indices, data, shift, x, out, bounds):
    """out = A x + shift, the row blocks in parallel; each row summed by one thread in
    the order of its entries, so ``out`` does not depend on the number of threads."""
    for b in prange(len(bounds) - 1):
        for i in range(bounds[b], bounds[b + 1]):
            acc = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                acc += data[k] * x[indices[k]]
            out[i] = acc + shift


@njit(**JIT_FLAGS)
def _matvec(indptr, indices, data, s, x, out, bounds):
    """out = (A + s 1 1^T / n) x."""
    _product(indptr, indices, data, _gauge_shift(s, x), x, out, bounds)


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
def residual(indptr, indices, data, s, b, x, work):
    """r = b - (A + s 1 1^T / n) x (``work`` is scratch)."""
    _matvec(indptr, indices, data, s, x, work, row_blocks(indptr, BLOCKS))
    return b - work


@njit(**JIT_FLAGS)
def pcg(indptr, indices, data, s, b, x, inv_diag, agg, cinv, rtol, maxiter, history):
    """Preconditioned CG; x is updated in place. The preconditioner is
    :func:`isph_teach.solvers.two_level.apply` (``cinv`` of size 0: Jacobi with ``inv_diag``).
    Returns (iterations, status): status 0 converged, 1 maxiter reached, 2 breakdown
    (p.Ap <= 0: not SPD)."""
    n = len(b)
    bounds = row_blocks(indptr, BLOCKS)
    ap = np.empty(n)
    rc = np.zeros(cinv.shape[0])
    ec = np.zeros(cinv.shape[0])
    r = residual(indptr, indices, data, s, b, x, ap)
    bnorm = np.sqrt(_dot(b, b))
    z = np.empty(n)
    precondition(inv_diag, agg, cinv, r, z, rc, ec)
    p = z.copy()
    rz = _dot(r, z)
    if np.sqrt(_dot(r, r)) <= rtol * bnorm:
        return 0, 0
    for it in range(1, maxiter + 1):
        _matvec(indptr, indices, data, s, p, ap, bounds)
        pap = _dot(p, ap)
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
def pbicgstab(indptr, indices, data, s, b, x, inv_diag, agg, cinv, rtol, maxiter, history):
    """Right-preconditioned BiCGSTAB (preconditioner as in :func:`pcg`); x is updated in
    place. Returns (iterations, status): 0 converged, 1 maxiter reached, 2 breakdown (rho
    or omega vanished). The two products a step run in parallel (:func:`_product`); the
    dot products are serial passes, and those of the vector updates ride along with them
    (each update with its norm)."""
    n = len(b)
    bounds = row_blocks(indptr, BLOCKS)
    v = np.zeros(n)
    p = np.zeros(n)
    t = np.empty(n)
    sv = np.empty(n)
    phat = np.empty(n)
    shat = np.empty(n)
    rc = np.zeros(cinv.shape[0])
    ec = np.zeros(cinv.shape[0])
    r = residual(indptr, indices, data, s, b, x, t)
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
        _matvec(indptr, indices, data, s, phat, v, bounds)
        rv = _dot(v, rhat)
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
        _matvec(indptr, indices, data, s, shat, t, bounds)
        tt, tsv = _dot2(t, t, sv)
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
