r"""The pressure Poisson equation of each scheme, assembled as one sparse system.

Unknowns: the pressure of every particle, fluid and wall. Rows:

* fluid rows, ``isph``: :math:`-D^-\{M_f G^+\{p\}\} = -\frac{\rho}{\Delta t} D^-\{u^*\}` (eq. 3,
  with the mask :math:`M_f` of METHOD-NOTES §6: G+ corrects the fluid only, so the system
  enforces exactly the divergence that the velocity update produces);
* fluid rows, ``delta-isph``: the same plus :math:`-\delta\,(L\{p\} - D^+\{G^-\{p\}\})`,
  which is :math:`-\delta \sum_j \omega_j \psi_{ij}\cdot\nabla W_{ij}` of eqs. (11)-(12),
  implicit in :math:`p^{n+1}`;
* fluid rows, ``brookshaw-isph``: :math:`-L\{p\} = -\frac{\rho}{\Delta t} D^-_f\{u^*\}`
  (divergence over fluid neighbours), except free-surface particles, which get
  :math:`p = 0`;
* wall rows: the extrapolation of :mod:`isph_teach.walls` (for Brookshaw with u*/dt in
  place of g: the Neumann condition of the projection, since L is not D-G and the walls'
  zero velocity cannot enter through the divergence consistently);
* every other particle (isolated fluid particles, walls away from the fluid):
  :math:`p = 0`, with its column removed too (its value is known),
  which keeps a symmetric fluid block symmetric.

A closed box (periodic, no free surface) has the constant pressure as a null mode; its
gauge (zero mean) is fixed in the solve, see :func:`isph_teach.linear_solvers.solve_linear`.
"""
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from .assembly import SLACK, assemble_dg_csr
from .matrices import OperatorMatrices
from .operators import divergence_minus, renormalisation_matrices
from .walls import wall_pressure_rows


@dataclass
class PressureSystem:
    A: sp.csr_matrix
    b: np.ndarray
    symmetric: bool
    fixed: np.ndarray      # rows with p = 0
    surface: np.ndarray    # free-surface particles given p = 0 (Brookshaw only)
    divergence: np.ndarray  # D-{u*}
    row_lengths: np.ndarray | None = None  # of the numba-assembled matrix (a hint for the next)
    aggregates: tuple | None = None  # (agg, n_coarse) for the two-level preconditioner


def assemble(kind, pairs, vol, is_fluid, level, ux, uy, rho, dt, g, delta=0.0,
             renormalise=False, surface=None, method="direct-numba", hint=None, scratch=None):
    """Build the system of scheme family ``kind`` ('dg' for D-G+ schemes, 'brookshaw').

    ``method``: 'direct-numba' (fast, :mod:`isph_teach.assembly`) or 'products' (sparse
    products of the operator matrices; slow, kept as the readable reference).
    ``hint``: ``row_lengths`` of the previous step's system (saves the numba assembly its
    counting pass; the matrix does not depend on it).
    ``scratch``: an :class:`isph_teach.assembly.Scratch` kept from step to step; the numba
    assembly then reuses its memory, and the matrix returned lives in it until the next
    assembly with the same scratch (the time loop solves it before that).
    """
    n = pairs.n
    # Brookshaw: walls enter through their Neumann rows, not through the divergence
    div = divergence_minus(pairs, vol, ux, uy, is_fluid if kind == "brookshaw" else None)
    has_nbr = np.diff(pairs.start) > 0
    if surface is None:
        surface = np.zeros(n, np.bool_)
    if kind == "brookshaw":
        solve_rows = is_fluid & has_nbr & ~surface
    else:
        solve_rows = is_fluid & has_nbr
    b = np.where(solve_rows, -(rho / dt) * div, 0.0)
    walls_active = bool(np.any(level > 0))
    if walls_active:
        accel = (ux / dt, uy / dt) if kind == "brookshaw" else None
        rows, cols, vals, rhs = wall_pressure_rows(pairs, level, is_fluid, rho, g, accel)
        b = b + rhs
    else:
        rows = cols = np.zeros(0, np.int64)
        vals = np.zeros(0)
    fixed = ~(solve_rows | (level > 0))
    b[fixed] = 0.0
    use_renorm = renormalise and delta > 0.0
    if kind == "dg" and method == "direct-numba":
        renorm = renormalisation_matrices(pairs, vol) if use_renorm else _IDENTITY(n)
        hint = np.zeros(0, np.int64) if hint is None else np.asarray(hint, np.int64)
        if scratch is not None and len(hint) == n:
            need = int(hint.sum()) + SLACK * n
            bufs = (scratch.take("pair_weights", (3, len(pairs.nbr)), np.float64),
                    scratch.take("indices", need, np.int32),
                    scratch.take("data", need, np.float64))
        else:
            bufs = (np.empty((0, 0)), np.empty(0, np.int32), np.empty(0))
        indptr, indices, data, lengths = assemble_dg_csr(
            pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, is_fluid,
            solve_rows, fixed, float(delta), renorm, rows, cols, vals,
            max(min(n, 4 * numba.get_num_threads()), 1), hint, *bufs)
        A = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    else:
        lengths = None
        A = _assemble_products(kind, pairs, vol, is_fluid, solve_rows, fixed, delta,
                               use_renorm, rows, cols, vals)
    symmetric = not walls_active and not use_renorm
    return PressureSystem(A, b, symmetric, fixed, surface & is_fluid, div, lengths)


def _IDENTITY(n):
    r = np.zeros((n, 4))
    r[:, 0] = 1.0
    r[:, 3] = 1.0
    return r


def _assemble_products(kind, pairs, vol, is_fluid, solve_rows, fixed, delta, use_renorm,
                       rows, cols, vals):
    n = pairs.n
    ops = OperatorMatrices(pairs, vol)
    if kind == "brookshaw":
        A_f = -ops.laplacian
    else:
        A_f = -ops.d_minus_g_plus(is_fluid)
        if delta > 0.0:
            if use_renorm:
                L = renormalisation_matrices(pairs, vol)
                gxm = sp.diags(L[:, 0]) @ ops.gx_minus + sp.diags(L[:, 1]) @ ops.gy_minus
                gym = sp.diags(L[:, 2]) @ ops.gx_minus + sp.diags(L[:, 3]) @ ops.gy_minus
                dpgm = ops.d_plus_g_minus(gxm, gym)
            else:
                dpgm = ops.d_plus_g_minus()
            A_f = A_f - delta * (ops.laplacian - dpgm)
    A = sp.diags(solve_rows.astype(np.float64)) @ A_f
    if len(rows):
        A = A + sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    keep = sp.diags((~fixed).astype(np.float64))
    return (keep @ A @ keep + sp.diags(fixed.astype(np.float64))).tocsr()
