"""The compiled solvers iterate on the rows left once the known zeros (p = 0 rows) are out:
the same iterates, bit for bit, as on the whole system, and the whole system when a known
zero is not one."""
import numpy as np
import pytest
import scipy.sparse as sp

from isph_teach import PAPER_ONLY, SolverSettings, solve_linear
from isph_teach.pressure.wall_rows import wall_layers_needed
from isph_teach.scenes import make_scene
from isph_teach.schemes import build_pressure_system, make_scheme
from isph_teach.solvers.krylov import pbicgstab, pcg, reduced_system
from isph_teach.solvers.two_level import TwoLevel, cell_aggregates


@pytest.fixture(scope="module")
def dambreak():
    """A delta-isph dam-break system (H/dx 24) with many p = 0 rows (the tank's lid)."""
    scene = make_scene("dambreak", 24)
    scheme = make_scheme("delta-isph", **PAPER_ONLY).resolved(scene)   # the paper's system
    model, state = scene.build(wall_layers_needed(scene.h, scene.dx, scheme.wall_reach))
    system = build_pressure_system(state, model, scheme, 2e-4)
    assert system.fixed.sum() > 0.2 * len(system.b)
    return state, model, system


def _whole_system_solve(A, b, x0, agg, nc, kernel):
    """The compiled kernel on every row (no row left out)."""
    A = sp.csr_matrix(A)
    two = TwoLevel(A, agg, nc)
    ip = A.indptr.astype(np.int32).view(np.uint32)
    ix = A.indices.astype(np.int32).view(np.uint32)
    x = x0.copy()
    its, status = kernel(ip[:-1], ip[1:], ix, A.data, 0.0, b, x, two.inv_diag, two.agg,
                         two.cinv, 1e-8, 2000, np.zeros(2000))
    return x, its


@pytest.mark.parametrize("method, kernel", [("numba-bicgstab", pbicgstab),
                                            ("numba-cg", pcg)])
def test_leaving_out_the_known_zeros_changes_no_iterate(dambreak, method, kernel):
    state, model, system = dambreak
    x0 = np.where(system.fixed, 0.0, 1e3 * (1.0 - state.y))
    agg, nc = system.aggregates
    x, info = solve_linear(system.A, system.b, x0=x0, aggregates=(agg, nc),
                           settings=SolverSettings(method=method, preconditioner="two-level",
                                                   fallback="none"))
    whole, its = _whole_system_solve(system.A, system.b, x0, agg, nc, kernel)
    assert info.iterations == its > 5
    assert np.array_equal(x, whole)
    assert np.all(x[system.fixed] == 0.0)


def test_a_zero_row_inside_an_aggregate_is_kept(dambreak):
    """With the p = 0 rows inside the coarse aggregates the coarse correction makes them
    nonzero during the iteration: they must stay in the system."""
    state, model, system = dambreak
    agg, nc = cell_aggregates(state.x, state.y, np.ones(len(state.x), np.bool_), model.dx)
    x0 = np.where(system.fixed, 0.0, 1e3 * (1.0 - state.y))
    x, info = solve_linear(system.A, system.b, x0=x0, aggregates=(agg, nc),
                           settings=SolverSettings(method="numba-bicgstab",
                                                   preconditioner="two-level",
                                                   fallback="none"))
    whole, its = _whole_system_solve(system.A, system.b, x0, agg, nc, pbicgstab)
    assert info.iterations == its
    assert np.array_equal(x, whole)


def test_rows_are_left_out_only_when_their_column_is_empty():
    # row 1 is an identity row with b = 0, but row 0 has an entry in column 1
    A = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]))
    ip = A.indptr.astype(np.int32).view(np.uint32)
    ix = A.indices.astype(np.int32).view(np.uint32)
    b = np.array([1.0, 0.0, 0.0])
    cols = np.empty(A.nnz, np.uint16)
    rows, rs, re, ok = reduced_system(ip, ix, b, np.zeros(3), 0.0, np.full(3, -1), False, cols)
    assert not ok
    # row 2 alone (b = 0, column empty elsewhere) is left out
    A2 = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 2.0]]))
    ip2 = A2.indptr.astype(np.int32).view(np.uint32)
    ix2 = A2.indices.astype(np.int32).view(np.uint32)
    rows, rs, re, ok = reduced_system(ip2, ix2, b, np.zeros(3), 0.0, np.full(3, -1), False,
                                      np.empty(A2.nnz, np.uint16))
    assert ok and list(rows) == [0, 1]
    x, info = solve_linear(A2, b, settings=SolverSettings(method="numba-bicgstab",
                                                          preconditioner="jacobi",
                                                          fallback="none"))
    assert info.converged and np.allclose(A2 @ x, b, atol=1e-12) and x[2] == 0.0


def test_an_identity_row_with_a_right_hand_side_is_kept():
    A = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 2.0]]))
    b = np.array([1.0, 0.0, 5.0])
    x, info = solve_linear(A, b, settings=SolverSettings(method="numba-bicgstab",
                                                         preconditioner="jacobi",
                                                         fallback="none"))
    assert info.converged and np.allclose(A @ x, b, atol=1e-12) and x[2] == 2.5
