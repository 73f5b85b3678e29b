r"""The pressure equations, each assembled as one sparse system over all particles.

Unknowns: the pressure of every particle, fluid and wall. Two equations are offered; a
scheme (:mod:`isph_teach.schemes`) says which it solves.

:class:`AdjointPressureEquation` (eqs. 3, 11-12 of De Leffe et al.), fluid rows

.. math:: -D^-\{M_f\, G^+\{p\}\} - \delta\,\bigl(L\{p\} - D^+\{G^-\{p\}\}\bigr)
          = -\frac{\rho}{\Delta t} D^-\{\mathbf u^*\},

with :math:`M_f` the fluid mask (G+ corrects the fluid only, so the system enforces exactly
the divergence that the velocity update produces). With :math:`\delta = 0` it is eq. (3);
with :math:`\delta > 0` the second term is
:math:`-\delta \sum_j \omega_j \psi_{ij}\cdot\nabla W_{ij}` of eqs. (11)-(12) (the identity is
:func:`isph_teach.pressure.delta_term.delta_diffusion`), implicit in :math:`p^{n+1}`.

:class:`BrookshawPressureEquation` (the "usual ISPH", Cummins & Rudman 1999, Shao & Lo
2003), fluid rows :math:`-L\{p\} = -\frac{\rho}{\Delta t} D^-_f\{\mathbf u^*\}` (divergence
over fluid neighbours), except detected free-surface particles, which get :math:`p = 0`.

Both, and every other row:

* wall rows: the extrapolation of :mod:`isph_teach.pressure.wall_rows` (for Brookshaw with
  u*/dt in place of g: the Neumann condition of the projection, since L is not D-G and the
  walls' zero velocity cannot enter through the divergence consistently);
* every other particle (isolated fluid particles, walls away from the fluid):
  :math:`p = 0`, with its column removed too (its value is known), which keeps a symmetric
  fluid block symmetric.

A closed box (periodic, no free surface) has the constant pressure as a null mode; its
gauge (zero mean) is fixed in the solve, see :func:`isph_teach.solvers.linear.solve_linear`.
"""
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from ..sph.operators import divergence_minus, renormalisation_matrices
from .assembly import SLACK, assemble_dg_csr
from .matrices import OperatorMatrices
from .wall_rows import wall_pressure_rows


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


class PressureEquation:
    """What the two equations share: the right-hand side, the wall rows, the fixed rows.

    A subclass sets ``uses_surface`` (True: detected free-surface particles get p = 0),
    ``fluid_divergence`` (True: D-{u*} over fluid neighbours only), ``neumann_walls``
    (True: the wall rows use u*/dt instead of g) and implements :meth:`fluid_matrix`.
    """

    uses_surface = False
    fluid_divergence = False
    neumann_walls = False

    def assemble(self, pairs, vol, is_fluid, level, ux, uy, rho, dt, g, surface=None,
                 method="direct-numba", hint=None, scratch=None):
        """The system at the predicted positions (``pairs``) for the predicted velocity.

        ``surface``: detected free-surface particles (used only if ``uses_surface``).
        ``method``: 'direct-numba' (fast, :mod:`isph_teach.pressure.assembly`) or
        'products' (sparse products of the operator matrices; slow, the readable reference).
        ``hint``: ``row_lengths`` of the previous step's system (saves the numba assembly
        its counting pass; the matrix does not depend on it). ``scratch``: an
        :class:`isph_teach.pressure.assembly.Scratch` kept from step to step; the numba
        assembly then reuses its memory, and the matrix returned lives in it until the
        next assembly with the same scratch (the time loop solves it before that).
        """
        n = pairs.n
        div = divergence_minus(pairs, vol, ux, uy, is_fluid if self.fluid_divergence else None)
        has_nbr = np.diff(pairs.start) > 0
        if surface is None or not self.uses_surface:
            surface = np.zeros(n, np.bool_)
        solve_rows = is_fluid & has_nbr & ~surface
        b = np.where(solve_rows, -(rho / dt) * div, 0.0)
        walls_active = bool(np.any(level > 0))
        if walls_active:
            accel = (ux / dt, uy / dt) if self.neumann_walls else None
            rows, cols, vals, rhs = wall_pressure_rows(pairs, level, is_fluid, rho, g, accel)
            b = b + rhs
        else:
            rows = cols = np.zeros(0, np.int64)
            vals = np.zeros(0)
        fixed = ~(solve_rows | (level > 0))
        b[fixed] = 0.0
        A, lengths = self.fluid_matrix(pairs, vol, is_fluid, solve_rows, fixed, (rows, cols, vals),
                                       method, hint, scratch)
        symmetric = not walls_active and self.symmetric_without_walls
        return PressureSystem(A, b, symmetric, fixed, surface & is_fluid, div, lengths)

    @property
    def symmetric_without_walls(self):
        """Whether the system is symmetric when no wall row enters."""
        return True

    def fluid_matrix(self, pairs, vol, is_fluid, solve_rows, fixed, wall, method, hint,
                     scratch):
        """(CSR matrix of the whole system, row lengths or None)."""
        raise NotImplementedError


def _finish(A_f, solve_rows, fixed, wall, n):
    """Fluid rows of A_f where solved, the wall rows, identity rows where fixed (columns
    of fixed particles removed)."""
    rows, cols, vals = wall
    A = sp.diags(solve_rows.astype(np.float64)) @ A_f
    if len(rows):
        A = A + sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    keep = sp.diags((~fixed).astype(np.float64))
    return (keep @ A @ keep + sp.diags(fixed.astype(np.float64))).tocsr()


@dataclass(frozen=True)
class AdjointPressureEquation(PressureEquation):
    """-D-{M_f G+{p}} - delta (L{p} - D+{G-{p}}) = -(rho/dt) D-{u*}: eq. (3) for delta = 0,
    eqs. (11)-(12) for delta > 0; ``renormalise``: the renormalised G- inside the delta
    term (the paper: no noticeable change)."""

    delta: float = 0.0
    renormalise: bool = False

    @property
    def _renormalised(self):
        return self.renormalise and self.delta > 0.0

    @property
    def symmetric_without_walls(self):
        return not self._renormalised

    def fluid_matrix(self, pairs, vol, is_fluid, solve_rows, fixed, wall, method, hint,
                     scratch):
        n = pairs.n
        if method == "direct-numba":
            renorm = renormalisation_matrices(pairs, vol) if self._renormalised \
                else _identity(n)
            hint = np.zeros(0, np.int64) if hint is None else np.asarray(hint, np.int64)
            if scratch is not None and len(hint) == n:
                need = int(hint.sum()) + SLACK * n
                bufs = (scratch.take("pair_weights", (3, len(pairs.nbr)), np.float64),
                        scratch.take("indices", need, np.int32),
                        scratch.take("data", need, np.float64))
            else:
                bufs = (np.empty((0, 0)), np.empty(0, np.int32), np.empty(0))
            rows, cols, vals = wall
            indptr, indices, data, lengths = assemble_dg_csr(
                pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.f, vol, is_fluid,
                solve_rows, fixed, float(self.delta), renorm, rows, cols, vals,
                max(min(n, 4 * numba.get_num_threads()), 1), hint, *bufs)
            return sp.csr_matrix((data, indices, indptr), shape=(n, n)), lengths
        ops = OperatorMatrices(pairs, vol)
        A_f = -ops.d_minus_g_plus(is_fluid)
        if self.delta > 0.0:
            if self._renormalised:
                L = renormalisation_matrices(pairs, vol)
                gxm = sp.diags(L[:, 0]) @ ops.gx_minus + sp.diags(L[:, 1]) @ ops.gy_minus
                gym = sp.diags(L[:, 2]) @ ops.gx_minus + sp.diags(L[:, 3]) @ ops.gy_minus
                dpgm = ops.d_plus_g_minus(gxm, gym)
            else:
                dpgm = ops.d_plus_g_minus()
            A_f = A_f - self.delta * (ops.laplacian - dpgm)
        return _finish(A_f, solve_rows, fixed, wall, n), None


@dataclass(frozen=True)
class BrookshawPressureEquation(PressureEquation):
    """-L{p} = -(rho/dt) D-_f{u*} with p = 0 on detected free-surface particles and the
    Neumann wall rows (Brookshaw 1985; Cummins & Rudman 1999)."""

    uses_surface = True
    fluid_divergence = True
    neumann_walls = True

    def fluid_matrix(self, pairs, vol, is_fluid, solve_rows, fixed, wall, method, hint,
                     scratch):
        ops = OperatorMatrices(pairs, vol)
        return _finish(-ops.laplacian, solve_rows, fixed, wall, pairs.n), None


def _identity(n):
    r = np.zeros((n, 4))
    r[:, 0] = 1.0
    r[:, 3] = 1.0
    return r
