"""Solving the pressure system A p = b, with the diagnostics a student needs to see.

Every solve returns a :class:`SolveInfo`: iterations, the *true* final relative residual
``||b - A p|| / ||b||`` (recomputed after the solver stops, not the solver's own estimate),
the convergence flag and the residual history (one entry per iteration; for CG and
BiCGSTAB the true residual of each iterate, for GMRES the preconditioned residual norm that
scipy reports). Nothing here raises on non-convergence: the caller decides.
"""
import warnings
from dataclasses import dataclass, field, replace

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .jacobi import inverse_diagonal
from .krylov import pbicgstab, pcg, reduced_system, residual
from .two_level import TwoLevel

# below this many matrix entries the compiled solvers' products run serially whatever the
# threads: waking a thread at every product then costs more than the product's second half
PARALLEL_MIN_ENTRIES = 100_000
METHODS = ("auto", "cg", "bicgstab", "gmres", "direct", "numba", "numba-cg", "numba-bicgstab")
PRECONDITIONERS = ("auto", "jacobi", "two-level", "ilu", "none")


@dataclass
class SolveInfo:
    """Diagnostics of one linear solve."""

    method: str
    preconditioner: str
    iterations: int
    residual: float
    converged: bool
    history: list = field(default_factory=list)


@dataclass(frozen=True)
class SolverSettings:
    """How the pressure system is solved.

    method: ``auto`` (CG for a symmetric system, BiCGSTAB otherwise: the compiled ones of
    :mod:`isph_teach.solvers.krylov` with the Jacobi or no preconditioner, scipy's with ILU),
    ``cg``, ``bicgstab``, ``gmres`` (scipy), ``direct`` (sparse LU; for small systems), or
    ``numba`` (the compiled CG or BiCGSTAB, as ``auto`` would pick), ``numba-cg``,
    ``numba-bicgstab``. The compiled ones run the whole iteration in numba (no Python per
    iteration); their history is the recurrence residual (free), scipy's the true residual
    of each iterate (one more product per iteration).
    preconditioner: ``jacobi``, ``two-level`` (Jacobi plus a coarse correction on cells of
    8 x 8 spacings, :mod:`isph_teach.solvers.two_level`), ``ilu`` (scipy methods only), ``none``,
    or ``auto``: the scheme's choice in a run (:meth:`isph_teach.schemes.Scheme.default_preconditioner`;
    a bare :func:`solve_linear` call takes two-level when it is given the aggregates,
    Jacobi when not).
    rtol: relative tolerance on ``||b - A p|| / ||b||``. record_history: keep the residual
    of every iteration. fallback: ``gmres`` (default)
    retries a BiCGSTAB solve that did not converge with GMRES(50) from the same initial guess
    and the same iteration budget, then, if that fails too, with a sparse LU (BiCGSTAB can
    break down on the hard systems of an impact, data/bench/README.md); the SolveInfo then
    reports method
    ``bicgstab+gmres`` (or ``bicgstab+gmres+direct``), the iterations of all attempts and
    the best residual. An ILU that cannot be built (a zero pivot) goes to the sparse LU
    directly (``bicgstab(ilu not built)+direct``).
    ``none`` keeps the failed result (for counting iterations of one method alone), and an
    ILU that cannot be built is a ``numpy.linalg.LinAlgError``.
    """

    method: str = "auto"
    preconditioner: str = "auto"
    rtol: float = 1e-8
    maxiter: int = 2000
    record_history: bool = True
    fallback: str = "gmres"

    def __post_init__(self):
        if self.fallback not in ("gmres", "none"):
            raise ValueError(f"solver fallback must be 'gmres' or 'none', got {self.fallback!r}")
        if self.method not in METHODS:
            raise ValueError(f"unknown solver method {self.method!r}; choose one of {METHODS}")
        if self.preconditioner not in PRECONDITIONERS:
            raise ValueError(
                f"unknown preconditioner {self.preconditioner!r}; choose one of {PRECONDITIONERS}"
            )
        if self.method.startswith("numba") and self.preconditioner == "ilu":
            raise ValueError(f"solver {self.method} supports the jacobi, two-level or no "
                             f"preconditioner, not ilu; use method cg/bicgstab for ilu")
        if not (0.0 < self.rtol < 1.0):
            raise ValueError(f"solver rtol must be in (0, 1), got {self.rtol!r}; try 1e-8")
        if int(self.maxiter) < 1:
            raise ValueError(f"solver maxiter must be >= 1, got {self.maxiter!r}")


class _GaugedOperator(spla.LinearOperator):
    """x -> A x + s mean(x) (see solve_linear)."""

    def __init__(self, A, s):
        super().__init__(np.float64, A.shape)
        self.csr, self.s = A, s

    def _matvec(self, x):
        x = np.ravel(x)
        return self.csr @ x + self.s * x.mean()

    def __matmul__(self, x):
        return self._matvec(x)

    def diagonal(self):
        return self.csr.diagonal() + self.s / self.shape[0]

    def tocsc(self):
        return self.csr.tocsc()


def _two_level(A, aggregates):
    if aggregates is None:
        raise ValueError("the two-level preconditioner needs the particle aggregates "
                         "(solve_linear(..., aggregates=(agg, n_coarse))); "
                         "use preconditioner='jacobi' for a bare matrix")
    csr, s = (A.csr, A.s) if isinstance(A, _GaugedOperator) else (A, 0.0)
    return TwoLevel(sp.csr_matrix(csr), aggregates[0], aggregates[1], s)


def _preconditioner(A, kind, aggregates=None):
    if kind == "none":
        return None
    if kind == "two-level":
        return spla.LinearOperator(A.shape, matvec=_two_level(A, aggregates),
                                   dtype=np.float64)
    if kind == "jacobi":
        inv = inverse_diagonal(A.diagonal())
        return spla.LinearOperator(A.shape, matvec=lambda v: inv * v, dtype=np.float64)
    try:
        ilu = spla.spilu(A.tocsc(), drop_tol=1e-5, fill_factor=20)
    except RuntimeError as exc:        # SuperLU: "Factor is exactly singular"
        raise np.linalg.LinAlgError(
            f"the ILU preconditioner could not be built ({exc}): the incomplete factors have "
            f"a zero pivot; use preconditioner='jacobi' or 'two-level'") from exc
    return spla.LinearOperator(A.shape, matvec=ilu.solve, dtype=np.float64)


def solve_linear(A, b, x0=None, settings=SolverSettings(), symmetric=False, mean_gauge=False,
                 aggregates=None):
    """Solve ``A x = b``; return ``(x, SolveInfo)``.

    ``aggregates``: ``(agg, n_coarse)`` of :func:`isph_teach.solvers.two_level.cell_aggregates`,
    needed by the two-level preconditioner.

    ``symmetric=True`` lets ``method='auto'`` pick CG (the caller vouches that A is
    symmetric positive definite on the solved rows).

    ``mean_gauge=True`` is for a closed box (periodic, no free surface), where constants are
    (nearly) in the null space of A: the part of b along the constant mode, which no
    pressure can satisfy, is removed (b <- b - mean(b)) and the operator becomes
    ``A x + s mean(x)`` with s = mean diagonal of A, which fixes the gauge to zero mean.
    The residual reported is that of this gauged system.
    """
    A = sp.csr_matrix(A)
    if settings.preconditioner == "auto":
        settings = replace(settings, preconditioner="two-level" if aggregates is not None
                           else "jacobi")
    if mean_gauge:
        b = b - b.mean()
        s = float(A.diagonal().mean())
        A_csr = A
        if settings.method == "direct":
            n = A.shape[0]
            ones = sp.csr_matrix(np.ones((n, 1)))
            K = sp.bmat([[A_csr, ones], [ones.T, None]], format="csc")
            xz = spla.spsolve(K, np.r_[b, 0.0])
            x = xz[:n]
            bn = float(np.linalg.norm(b))
            res = float(np.linalg.norm(b - A_csr @ x - s * x.mean())) / bn if bn else 0.0
            return x, SolveInfo("direct", "none", 1, res, bool(res <= max(settings.rtol, 1e-10)),
                                [res])
        A = _GaugedOperator(A_csr, s)
    bnorm = float(np.linalg.norm(b))
    method = settings.method
    if method in ("auto", "numba"):
        compiled = method == "numba" or settings.preconditioner != "ilu"
        method = ("numba-" if compiled else "") + ("cg" if symmetric else "bicgstab")
    if bnorm == 0.0:
        return np.zeros_like(b), SolveInfo(method, settings.preconditioner, 0, 0.0, True, [0.0])
    if method == "direct":
        x = spla.spsolve(A.tocsc(), b)
        res = float(np.linalg.norm(b - A @ x)) / bnorm
        ok = bool(np.isfinite(res) and res <= max(settings.rtol, 1e-10))
        return x, SolveInfo("direct", "none", 1, res, ok, [res])
    if method.startswith("numba"):
        x, info = _solve_numba(A, b, x0, settings, method, bnorm, aggregates)
    else:
        try:
            x, info = _krylov(A, b, x0, settings, method, bnorm, aggregates)
        except np.linalg.LinAlgError:
            # the ILU could not be built: with the fallback allowed, the sparse LU it ends
            # in anyway (GMRES would need the same preconditioner); without, the error
            if settings.fallback != "gmres" or isinstance(A, _GaugedOperator):
                raise
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", spla.MatrixRankWarning)   # reported unconverged
                return _direct(A, b, bnorm, settings, f"{method}(ilu not built)+direct")
    if not info.converged and method.endswith("bicgstab") and settings.fallback == "gmres":
        x, info = _fallback(A, b, x0, settings, bnorm, x, info, aggregates)
    return x, info


def _direct(A, b, bnorm, settings, label):
    """Sparse LU, converged if its residual is within ten times rtol (and finite): the last
    step of a fallback."""
    x = spla.spsolve(A.tocsc(), b)
    r = float(np.linalg.norm(b - A @ x)) / bnorm
    ok = bool(np.isfinite(r) and r <= 10.0 * settings.rtol)
    return x, SolveInfo(label, "none", 1, r, ok, [r])


def _fallback(A, b, x0, settings, bnorm, x, info, aggregates):
    """GMRES(50) with the same iteration budget (maxiter inner iterations), then sparse LU."""
    capped = SolverSettings(method="gmres", preconditioner=settings.preconditioner,
                            rtol=settings.rtol, maxiter=max(settings.maxiter // 50, 1),
                            record_history=settings.record_history, fallback="none")
    steps = [(x, info)]
    x2, info2 = _krylov(A, b, x0, capped, "gmres", bnorm, aggregates)
    steps.append((x2, info2))
    label = info.method + "+gmres"
    if not info2.converged and A.shape[0] <= 200_000 and not isinstance(A, _GaugedOperator):
        steps.append(_direct(A, b, bnorm, settings, "direct"))
        label += "+direct"
    x_best, best = min(steps, key=lambda s: s[1].residual if np.isfinite(s[1].residual)
                       else np.inf)
    its = sum(s[1].iterations for s in steps)
    hist = [h for s in steps for h in s[1].history]
    return x_best, SolveInfo(label, settings.preconditioner, its, best.residual,
                             best.converged, hist)


def _krylov(A, b, x0, settings, method, bnorm, aggregates=None):
    M = _preconditioner(A, settings.preconditioner, aggregates)
    history = []
    if method == "gmres":
        def cb(pr_norm):
            history.append(float(pr_norm))
        x, info = spla.gmres(A, b, x0=x0, rtol=settings.rtol, atol=0.0, restart=50,
                             maxiter=settings.maxiter, M=M, callback=cb,
                             callback_type="pr_norm")
        iterations = len(history)
    else:
        count = [0]

        def cb(xk):
            count[0] += 1
            if settings.record_history:
                history.append(float(np.linalg.norm(b - A @ xk)) / bnorm)
        solver = spla.cg if method == "cg" else spla.bicgstab
        x, info = solver(A, b, x0=x0, rtol=settings.rtol, atol=0.0,
                         maxiter=settings.maxiter, M=M, callback=cb)
        iterations = count[0]
    res = float(np.linalg.norm(b - A @ x)) / bnorm
    # scipy's test uses its recurrence residual; accept drift of the true residual up to
    # ten times the tolerance, and report the true one in any case.
    ok = bool(info == 0 and np.isfinite(res) and res <= 10.0 * settings.rtol)
    return x, SolveInfo(method, settings.preconditioner, iterations, res, ok, history)


def _solve_numba(A, b, x0, settings, method, bnorm, aggregates=None):
    if isinstance(A, _GaugedOperator):
        csr, s = A.csr, A.s
    else:
        csr, s = A, 0.0
    csr = sp.csr_matrix(csr)
    n = csr.shape[0]
    # 32-bit indices as scipy keeps them, viewed as unsigned: numba then skips the
    # negative-index fix-up on every x[indices[k]] (about half the time of a product)
    indptr = csr.indptr.astype(np.int32, copy=False).view(np.uint32)
    indices = csr.indices.astype(np.int32, copy=False).view(np.uint32)
    data = csr.data.astype(np.float64, copy=False)
    agg, cinv = np.zeros(n, np.int64), np.zeros((0, 0))
    label = settings.preconditioner
    if settings.preconditioner == "two-level":
        two = _two_level(A, aggregates)
        inv, agg, cinv = two.inv_diag, two.agg, two.cinv
        if not two.coarse_ok:
            label = "two-level (coarse system singular: Jacobi only)"
    elif settings.preconditioner == "jacobi":
        inv = inverse_diagonal(A.diagonal())
    else:
        inv = np.ones(n)
    x = np.zeros(n) if x0 is None else np.array(x0, dtype=np.float64)
    hist = np.zeros(int(settings.maxiter))
    kernel = pcg if method == "numba-cg" else pbicgstab
    # the products in parallel only when there are threads and the matrix is large enough
    # to pay for waking them at every product (data/bench/README.md)
    fused = numba.get_num_threads() == 1 or len(data) < PARALLEL_MIN_ENTRIES
    b = np.ascontiguousarray(b, np.float64)
    # the iteration runs on the rows left once the known zeros are out (p = 0 rows:
    # identical iterates, shorter vectors), with 16-bit column numbers when they fit (the
    # product is memory-bound: 10 bytes an entry instead of 12)
    cols = np.empty(len(indices), np.uint16 if n <= 2 ** 16 else np.uint32)
    rows, row_start, row_end, ok = reduced_system(indptr, indices, b, x, float(s), agg,
                                                  cinv.shape[0] > 0, cols)
    if not ok:
        rows, row_start, row_end = np.arange(n), indptr[:-1], indptr[1:]
        cols = indices
    xr = x[rows]
    iterations, status = kernel(row_start, row_end, cols, data, float(s), b[rows], xr,
                                inv[rows], agg[rows], cinv, float(settings.rtol),
                                int(settings.maxiter), hist, fused)
    x[rows] = xr
    # the true residual of the whole system, with the same compiled product (A @ x of a
    # _GaugedOperator is the same), computed on the kept rows: a left-out row's is exactly
    # 0 - A_ii 0 = 0, so the vector, and its norm, are those of the whole product
    r = np.zeros(n)
    r[rows] = residual(row_start, row_end, cols, data, float(s), b[rows], xr,
                       np.empty(len(rows)))
    res = float(np.linalg.norm(r)) / bnorm
    ok = bool(status == 0 and np.isfinite(res) and res <= 10.0 * settings.rtol)
    history = hist[:iterations].tolist() if settings.record_history else []
    return x, SolveInfo(method, label, int(iterations), res, ok, history)
