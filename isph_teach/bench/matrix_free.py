r"""Matrix-free product against the assembled one: what a PPE iteration costs either way.

The Krylov solvers multiply by the assembled D-G+ system
(:mod:`isph_teach.pressure.assembly`; at the H/dx 64 dam break 41 entries a row on average,
67 in a fluid row). The alternative, never assembling it, applies the same operator to a
vector in two passes over the neighbour pairs. With
:math:`\mathbf w_{kl} = \omega_l \nabla W_{kl}`, :math:`\mathbf C_k = \sum_l \mathbf w_{kl}`,
:math:`m_k` the fluid mask and :math:`\mathbf s_k = \sum_l \mathbf w_{kl}\, p_l`:

1. per particle k: :math:`G^+\{p\}_k = \mathbf s_k + \mathbf C_k p_k`,
   :math:`G^-\{p\}_k = \mathbf s_k - \mathbf C_k p_k`, then
   :math:`\mathbf v_k = m_k G^+_k - \delta G^-_k` and
   :math:`\mathbf u_k = m_k G^+_k + \delta G^-_k`;
2. per solved row i:

   .. math:: (A p)_i = -\Bigl[\sum_k \bigl(\mathbf w_{ik}\cdot\mathbf v_k
             - 2\delta\,\omega_k F_{ik}\, p_k\bigr) - \mathbf C_i\cdot\mathbf u_i
             + 2\delta\, p_i \sum_k \omega_k F_{ik}\Bigr],

the row of eqs. (3) and (11)-(12) that the assembly builds (its docstring: the two-hop sum
over k and l, regrouped by the middle particle k), with the p = 0 columns read as zeros.
Wall rows and identity rows stay a small assembled matrix. The first pass reads about 36
bytes a pair (an index, three interleaved weights, the gathered p), the second about 52 (the
same and the gathered v and p): 15 MB a product at H/dx 64 against the assembled matrix's
6.7 MB (12 bytes an entry, 8 of value and 4 of column, in one pass). More bytes a product,
but no assembly.

``isph-teach bench matrix-free`` times both on the first system of the H/dx 64 dam break
(``data/bench/matrix_free.csv``). Only the product is measured: a matrix-free solver would
also need the diagonal and the coarse matrix of the two-level preconditioner
(:mod:`isph_teach.solvers.two_level`) by another route, which this leaves out (in its
favour). Renormalisation inside the delta term is not covered (off by default, as in the
paper).
"""
import os
import time

import numpy as np
from numba import njit, prange

from ..jit import BLOCKS, PARALLEL_JIT_FLAGS, work_blocks

COLUMNS = ("threads", "rows", "solved_rows", "entries", "pairs", "csr_product_ms",
           "matrix_free_product_ms", "matrix_free_setup_ms", "assembly_ms", "products_per_step",
           "csr_ms_per_step", "matrix_free_ms_per_step", "max_relative_difference")
RESOLUTION = 64      # the cost suite's largest dam break (issue 17's case)


@njit(**PARALLEL_JIT_FLAGS)
def _first_pass(start, nbr, w3, cx, cy, m, delta, p, vp, u2):
    """v_k and p_k interleaved in ``vp`` (3 a particle), u_k in ``u2`` (2 a particle), for
    every particle (module docstring)."""
    blocks = work_blocks(start, BLOCKS)
    for b in prange(len(blocks) - 1):
        for k in range(blocks[b], blocks[b + 1]):
            sx = 0.0
            sy = 0.0
            for a in range(np.uint64(start[k]), np.uint64(start[k + 1])):
                q = p[np.uint64(nbr[a])]
                sx += w3[3 * a] * q
                sy += w3[3 * a + 1] * q
            mk = 1.0 if m[k] else 0.0
            pk = p[k]
            gpx = sx + cx[k] * pk
            gpy = sy + cy[k] * pk
            gmx = sx - cx[k] * pk
            gmy = sy - cy[k] * pk
            vp[3 * k] = mk * gpx - delta * gmx
            vp[3 * k + 1] = mk * gpy - delta * gmy
            vp[3 * k + 2] = pk
            u2[2 * k] = mk * gpx + delta * gmx
            u2[2 * k + 1] = mk * gpy + delta * gmy


@njit(**PARALLEL_JIT_FLAGS)
def _second_pass(start, nbr, w3, diag, cx, cy, rows, bounds, vp, u2, out):
    """(A p)_i of the module docstring for the solved rows ``rows`` (written to out[i]);
    the pair weights interleaved in ``w3`` as (w_x, w_y, -2 delta omega F)."""
    for b in prange(len(bounds) - 1):
        for r in range(bounds[b], bounds[b + 1]):
            i = rows[r]
            acc = 0.0
            for a in range(np.uint64(start[i]), np.uint64(start[i + 1])):
                k = np.uint64(nbr[a])
                acc += w3[3 * a] * vp[3 * k] + w3[3 * a + 1] * vp[3 * k + 1] \
                    + w3[3 * a + 2] * vp[3 * k + 2]
            out[i] = -(acc - (cx[i] * u2[2 * i] + cy[i] * u2[2 * i + 1])
                       + diag[i] * vp[3 * i + 2])


def setup(pairs, vol, delta, solved_rows):
    """What every matrix-free product of one step reads, computed once a step: per pair
    (w_x, w_y, -2 delta omega F) interleaved, per particle C and 2 delta sum omega F, the
    column numbers as unsigned 32-bit, the solved rows in blocks of equal pairs."""
    from ..pressure.assembly import pair_weights
    npair = pairs.n_pairs
    wx, wy, wl = np.empty(npair), np.empty(npair), np.empty(npair)
    cx, cy = pair_weights(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, wx, wy, wl)
    w3 = np.empty(3 * npair)
    w3[0::3], w3[1::3], w3[2::3] = wx, wy, -2.0 * delta * wl
    counts = np.diff(pairs.start)
    diag = 2.0 * delta * np.bincount(np.repeat(np.arange(pairs.n), counts), weights=wl,
                                     minlength=pairs.n)
    offsets = np.concatenate([[0], np.cumsum(counts[solved_rows])])
    return dict(w3=w3, cx=cx, cy=cy, diag=diag, nbr=pairs.nbr.astype(np.uint32),
                bounds=work_blocks(offsets, BLOCKS))


def apply(pairs, weights, is_fluid, delta, solved_rows, p, out, scratch):
    """out[solved_rows] = (A p)[solved_rows] without the matrix (``p`` zero where p is
    fixed; other entries of ``out`` untouched). ``weights``: :func:`setup`; ``scratch``: two
    float arrays of lengths 3 n and 2 n."""
    w = weights
    vp, u2 = scratch
    _first_pass(pairs.start, w["nbr"], w["w3"], w["cx"], w["cy"], is_fluid, float(delta), p,
                vp, u2)
    _second_pass(pairs.start, w["nbr"], w["w3"], w["diag"], w["cx"], w["cy"], solved_rows,
                 w["bounds"], vp, u2, out)
    return out


def product(system, pairs, state, delta, p):
    """A p for the whole ``system`` (built with ``build_pressure_system(...,
    with_pairs=True)``, which also gives ``pairs`` and the predicted ``state``): the solved
    rows matrix-free (:func:`apply`), the others (wall and identity rows) from the matrix.
    ``p`` is read as zero where p is fixed. For lessons and tests; the suite times the parts."""
    rows = solved_rows(system, pairs, state.is_fluid)
    n = pairs.n
    q = np.where(system.fixed, 0.0, np.asarray(p, np.float64))
    out = system.A @ q
    apply(pairs, setup(pairs, state.vol, delta, rows), state.is_fluid, delta, rows, q, out,
          [np.empty(3 * n), np.empty(2 * n)])
    return out


def bytes_per_product(system, pairs, state):
    """(assembled, matrix-free): the bytes one product reads, counted as the module
    docstring does (12 an entry; 36 a pair in the first pass and 52 a pair of a solved row
    in the second), vectors and row pointers left out."""
    rows = solved_rows(system, pairs, state.is_fluid)
    second = int(np.diff(pairs.start)[rows].sum())
    return 12 * system.A.nnz, 36 * pairs.n_pairs + 52 * second


def dam_break_system(resolution=RESOLUTION, scheme="delta-isph"):
    """(system, pairs at r*, predicted state, pressure equation) of the first step of the
    dam break at ``resolution`` with ``scheme`` and its default options."""
    from ..schemes import build_pressure_system, make_scheme
    from ..simulation.loop import run
    r = run("dambreak", scheme, resolution=resolution, t_end=1e-9)
    resolved = make_scheme(scheme).resolved(r.scene)
    system, pairs, moved = build_pressure_system(r.state, r.model, resolved,
                                                 r.history[-1].dt, with_pairs=True)
    return system, pairs, moved, resolved.pressure_equation()


def solved_rows(system, pairs, is_fluid):
    """Indices of the rows a matrix-free product computes: the fluid rows that are solved
    (the others are wall rows and p = 0 rows)."""
    return np.flatnonzero(is_fluid & (np.diff(pairs.start) > 0) & ~system.fixed)


def _best(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def measure(thread_counts=(1,), resolution=RESOLUTION, repeats=50, rounds=4,
            products_per_step=None):
    """Rows of the suite, one per thread count: times (ms) of one assembled and one
    matrix-free product (wall rows included in both), of the matrix-free set-up and of the
    assembly. ``rounds`` rounds go through every timing at every thread count in turn (a
    busy moment spoils one round, not one column), each timing the minimum of ``repeats``
    calls (a tenth of them for the set-up and the assembly); each entry is the minimum over
    the rounds."""
    import numba
    import scipy.sparse as sp
    from ..solvers.krylov import _matvec, product_blocks
    system, pairs, moved, eq = dam_break_system(resolution)
    if eq.renormalise:
        raise ValueError("the matrix-free product covers delta-isph without renormalisation")
    A, fixed, f = system.A, system.fixed, moved.is_fluid
    rows = solved_rows(system, pairs, f)
    solved = np.zeros(len(f), np.bool_)
    solved[rows] = True
    rest = (sp.diags((~solved).astype(float)) @ A).tocsr()      # wall and identity rows
    csr = [a.astype(np.uint32) for a in (A.indptr[:-1], A.indptr[1:], A.indices)]
    rcsr = [a.astype(np.uint32) for a in (rest.indptr[:-1], rest.indptr[1:], rest.indices)]
    bounds, rbounds = product_blocks(csr[0], csr[1]), product_blocks(rcsr[0], rcsr[1])
    n = A.shape[0]
    p = np.where(fixed, 0.0, np.random.default_rng(1).standard_normal(n))
    out_csr, out_mf = np.empty(n), np.empty(n)
    weights = setup(pairs, moved.vol, eq.delta, rows)
    scratch = [np.empty(3 * n), np.empty(2 * n)]

    def product():
        _matvec(csr[0], csr[1], csr[2], A.data, 0.0, p, out_csr, bounds)

    def matrix_free():
        _matvec(rcsr[0], rcsr[1], rcsr[2], rest.data, 0.0, p, out_mf, rbounds)
        apply(pairs, weights, f, eq.delta, rows, p, out_mf, scratch)

    timings = {
        "csr_product_ms": (product, repeats),
        "matrix_free_product_ms": (matrix_free, repeats),
        "matrix_free_setup_ms": (lambda: setup(pairs, moved.vol, eq.delta, rows),
                                 max(repeats // 10, 3)),
        "assembly_ms": (_assembly(pairs, moved, eq, system, solved), max(repeats // 10, 3)),
    }
    best = {(t, key): np.inf for t in thread_counts for key in timings}
    before = numba.get_num_threads()
    try:
        for _ in range(rounds):
            for threads in thread_counts:
                numba.set_num_threads(threads)
                for key, (fn, reps) in timings.items():
                    best[threads, key] = min(best[threads, key], _best(fn, reps))
    finally:
        numba.set_num_threads(before)
    product()
    matrix_free()
    diff = float(np.max(np.abs(out_mf - out_csr)) / np.max(np.abs(out_csr)))
    k = products_per_step or _products_per_step(resolution)
    out = []
    for threads in thread_counts:
        row = dict(threads=threads, rows=n, solved_rows=len(rows), entries=A.nnz,
                   pairs=pairs.n_pairs, products_per_step=k, max_relative_difference=diff)
        row.update({key: best[threads, key] for key in timings})
        row["csr_ms_per_step"] = row["assembly_ms"] + k * row["csr_product_ms"]
        row["matrix_free_ms_per_step"] = (row["matrix_free_setup_ms"]
                                          + k * row["matrix_free_product_ms"])
        out.append(row)
    return out


def _assembly(pairs, moved, eq, system, solved):
    """A function that assembles the fluid matrix again as the time loop does after its
    first step (the last row lengths as the hint, a kept scratch, filled once here): what
    the assembly costs in a run."""
    from ..pressure.assembly import Scratch
    A = system.A.tocoo()
    keep = ~solved[A.row] & ~system.fixed[A.row]          # the wall rows, grouped by row
    wall = (A.row[keep].astype(np.int64), A.col[keep].astype(np.int64), A.data[keep])
    args = (pairs, moved.vol, moved.is_fluid, solved, system.fixed, wall, "direct-numba",
            system.row_lengths, Scratch())
    eq.fluid_matrix(*args)
    return lambda: eq.fluid_matrix(*args)


def _products_per_step(resolution):
    """Products a step in a run: 2 per BiCGSTAB iteration and one for the residual, at the
    mean iterations of the cost suite's dam-break run (:mod:`isph_teach.bench.cost`)."""
    from ..simulation.loop import run
    from .cost import CASES
    r = run("dambreak", "delta-isph", resolution=resolution, t_end=CASES["dambreak"]["t_end"])
    return 2 * r.summary()["ppe_iterations_mean"] + 1


def main(args):
    from .machine import describe
    from .results import header, write_csv
    import numba
    os.makedirs(args.out, exist_ok=True)
    machine = describe()
    load = os.getloadavg()[0]
    res = 16 if args.quick else RESOLUTION
    rows = measure(sorted({1, numba.config.NUMBA_NUM_THREADS}), resolution=res,
                   repeats=10 if args.quick else 50, rounds=2 if args.quick else 4)
    for row in rows:
        print(f"threads {row['threads']}: product {row['csr_product_ms']:.3f} ms assembled, "
              f"{row['matrix_free_product_ms']:.3f} ms matrix-free; per step "
              f"{row['csr_ms_per_step']:.1f} / {row['matrix_free_ms_per_step']:.1f} ms",
              flush=True)
    lines = header("matrix-free suite", machine, args.argv,
                   f"first system of the delta-isph dam break at resolution {res}; "
                   f"products_per_step from the cost suite's run of it; minimum of repeated "
                   f"timings, thread counts interleaved over rounds; per step = assembly (or "
                   f"the matrix-free set-up) + products_per_step products; load average "
                   f"before {load:.2f}")
    path = write_csv(os.path.join(args.out, "matrix_free.csv"), COLUMNS, rows, lines)
    print(f"wrote {path} (the machine is in its header; no figure)")
    return 0
