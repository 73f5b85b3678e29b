"""The two-level preconditioner: its pieces against their definitions, and what it buys."""
import numpy as np
import pytest
import scipy.sparse as sp

from isph_teach import PAPER_ONLY, SolverSettings, solve_linear
from isph_teach.scenes import make_scene
from isph_teach.pressure.wall_rows import wall_layers_needed
from isph_teach.schemes import build_pressure_system, make_scheme
from isph_teach.solvers.two_level import TwoLevel, cell_aggregates, coarse_matrix


def _build(scene, scheme):
    return scene.build(wall_layers_needed(scene.h, scene.dx, scheme.wall_reach))


@pytest.fixture(scope="module")
def dambreak_system():
    """The delta-isph pressure system of a dam break column at H/dx = 32, just released."""
    scene = make_scene("dambreak", 32)
    scheme = make_scheme("delta-isph", **PAPER_ONLY).resolved(scene)   # the paper's system
    model, state = _build(scene, scheme)
    system = build_pressure_system(state, model, scheme, 2e-4)
    return state, model, system


def _prolongation(agg, nc):
    rows = np.flatnonzero(agg >= 0)
    return sp.csr_matrix((np.ones(len(rows)), (rows, agg[rows])), shape=(len(agg), nc))


def test_aggregates_cover_the_active_particles_once():
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0, 1, 3000), rng.uniform(0, 0.5, 3000)
    active = rng.uniform(size=3000) < 0.9
    agg, nc = cell_aggregates(x, y, active, 0.01, cell=8)
    assert np.all(agg[~active] == -1) and np.all(agg[active] >= 0)
    assert set(agg[active]) == set(range(nc))
    # 8 spacings = 0.08: about 13 x 7 cells
    assert 70 <= nc <= 13 * 7
    # a cap on the coarse size enlarges the cells
    agg2, nc2 = cell_aggregates(x, y, active, 0.01, cell=1, max_coarse=50)
    assert 0 < nc2 <= 50 and np.all(agg2[active] >= 0)
    with pytest.raises(ValueError, match="coarse cell"):
        cell_aggregates(x, y, active, 0.01, cell=0)


@pytest.mark.parametrize("shift", [0.0, 3.5])
def test_coarse_matrix_is_the_galerkin_product(dambreak_system, shift):
    _, _, system = dambreak_system
    agg, nc = system.aggregates
    A = system.A.tocsr()
    n = A.shape[0]
    P = _prolongation(agg, nc)
    expected = (P.T @ (A + shift * sp.csr_matrix(np.ones((n, n))) / n) @ P).toarray()
    got, diag = coarse_matrix(A.indptr, A.indices, A.data, agg, nc, shift)
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * abs(expected).max())
    assert np.array_equal(diag, A.diagonal())


def test_preconditioner_is_jacobi_plus_coarse_solve(dambreak_system):
    _, _, system = dambreak_system
    agg, nc = system.aggregates
    A = system.A.tocsr()
    M = TwoLevel(A, agg, nc, omega=0.7)
    r = np.random.default_rng(1).normal(size=A.shape[0])
    P = _prolongation(agg, nc)
    Ac = (P.T @ A @ P).toarray()
    expected = 0.7 * r / A.diagonal() + P @ np.linalg.solve(Ac, P.T @ r)
    assert np.allclose(M(r), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", ["numba-bicgstab", "bicgstab", "gmres"])
def test_same_answer_fewer_iterations_than_jacobi(dambreak_system, method):
    state, _, system = dambreak_system
    x0 = np.where(system.fixed, 0.0, state.p)
    out = {}
    for pc in ("jacobi", "two-level"):
        out[pc] = solve_linear(system.A, system.b, x0=x0, aggregates=system.aggregates,
                               settings=SolverSettings(method=method, preconditioner=pc,
                                                       rtol=1e-9, fallback="none"))
    (xj, ij), (xt, it) = out["jacobi"], out["two-level"]
    assert ij.converged and it.converged
    assert np.linalg.norm(xt - xj) <= 1e-6 * np.linalg.norm(xj)
    assert it.iterations < 0.7 * ij.iterations, (it.iterations, ij.iterations)


def test_two_level_in_a_closed_box_respects_the_gauge():
    scene = make_scene("taylor-green", 20)
    scheme = make_scheme("delta-isph").resolved(scene)
    model, state = _build(scene, scheme)
    system = build_pressure_system(state, model, scheme, 1e-3)
    sols = [solve_linear(system.A, system.b, aggregates=system.aggregates, mean_gauge=True,
                         symmetric=True,
                         settings=SolverSettings(method="numba", preconditioner=pc,
                                                 rtol=1e-10))
            for pc in ("jacobi", "two-level")]
    (x1, i1), (x2, i2) = sols
    assert i1.converged and i2.converged
    # the same gauge as with Jacobi (the mean of b is removed, A + s 1 1^T / n is solved)
    assert abs(x2.mean() - x1.mean()) <= 1e-6 * np.abs(x1).max()
    assert np.linalg.norm(x2 - x1) <= 1e-6 * np.linalg.norm(x1)


def test_auto_preconditioner_rule():
    walls = _build(make_scene("dambreak", 8), make_scheme("delta-isph"))[0]
    box = _build(make_scene("taylor-green", 10), make_scheme("delta-isph"))[0]
    for name, model, expected in (("delta-isph", walls, "two-level"),
                                  ("brookshaw-isph", walls, "two-level"),
                                  ("isph", walls, "jacobi"), ("delta-isph", box, "jacobi")):
        assert make_scheme(name).solver_settings(model).preconditioner == expected
    chosen = make_scheme("delta-isph", solver=SolverSettings(preconditioner="jacobi"))
    assert chosen.solver_settings(walls).preconditioner == "jacobi"
    with pytest.raises(ValueError, match="aggregates"):
        solve_linear(sp.identity(4, format="csr"), np.ones(4),
                     settings=SolverSettings(preconditioner="two-level"))
