import numpy as np
import pytest

from isph_teach import PAPER_ONLY, SolverSettings, solve_linear
from isph_teach.sph.neighbours import find_pairs
from isph_teach.pressure.system import AdjointPressureEquation, BrookshawPressureEquation
from isph_teach.pressure.wall_rows import wall_layers_needed, wall_levels
from isph_teach.scenes import make_scene
from isph_teach.schemes import build_pressure_system, make_scheme


def assemble(kind, *args, delta=0.0, renormalise=False, **options):
    """The system of equation ``kind`` ('dg': adjoint with delta, 'brookshaw')."""
    eq = (AdjointPressureEquation(delta=delta, renormalise=renormalise) if kind == "dg"
          else BrookshawPressureEquation())
    return eq.assemble(*args, **options)


@pytest.fixture
def tank():
    rng = np.random.default_rng(3)
    sc = make_scene("hydrostatic", 12)
    model, st = sc.build(6)
    f = st.is_fluid
    st.x[f] += rng.normal(0, 0.1 * sc.dx, f.sum())
    pairs = find_pairs(st.x, st.y, model.h)
    level = wall_levels(pairs.start, pairs.nbr, f, True)
    ux, uy = rng.normal(size=st.n) * f, rng.normal(size=st.n) * f
    return st, pairs, level, ux, uy


@pytest.mark.parametrize("delta, renormalise", [(0.0, False), (0.05, False), (0.05, True)])
def test_direct_assembly_equals_operator_products(tank, delta, renormalise):
    st, pairs, level, ux, uy = tank
    args = ("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81))
    a = assemble(*args, delta=delta, renormalise=renormalise).A
    b = assemble(*args, delta=delta, renormalise=renormalise, method="products").A
    assert abs(a - b).max() < 1e-12 * abs(b).max()


def _identical(a, b):
    a, b = a.tocsr(), b.tocsr()
    a.sort_indices()
    b.sort_indices()
    return (np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
            and np.array_equal(a.data, b.data))


def test_row_length_hint_changes_nothing_but_speed(tank):
    st, pairs, level, ux, uy = tank
    args = ("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81))
    exact = assemble(*args, delta=0.02)
    assert exact.row_lengths is not None and exact.row_lengths.sum() == exact.A.nnz
    # a good hint (one pass + packing), a hint too short for every row (overflow ->
    # the counting path), and a hint of the wrong size (ignored)
    for hint in (exact.row_lengths, np.zeros(pairs.n, np.int64), np.ones(3, np.int64)):
        other = assemble(*args, delta=0.02, hint=hint)
        assert _identical(other.A, exact.A)
        assert np.array_equal(other.row_lengths, exact.row_lengths)


def test_scratch_memory_changes_nothing_and_is_reused(tank):
    import pickle

    from isph_teach.pressure.assembly import Scratch
    st, pairs, level, ux, uy = tank
    args = ("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81))
    exact = assemble(*args, delta=0.02)
    scratch = Scratch()
    # no hint: the scratch is not used (the counting path makes new arrays)
    first = assemble(*args, delta=0.02, scratch=scratch)
    assert _identical(first.A, exact.A)
    hint = first.row_lengths
    one = assemble(*args, delta=0.02, hint=hint, scratch=scratch)
    assert _identical(one.A, exact.A)
    buf = scratch.take("data", 1, np.float64)
    assert np.shares_memory(one.A.data, buf)
    # the next assembly with the same scratch writes into the same memory
    two = assemble(*args, delta=0.0, hint=hint, scratch=scratch)
    assert np.shares_memory(two.A.data, buf)
    assert _identical(two.A, assemble(*args, delta=0.0).A)
    # a checkpoint does not carry the buffers
    assert pickle.loads(pickle.dumps(scratch))._arrays == {}


def test_assembly_does_not_depend_on_the_number_of_threads(tank):
    numba = pytest.importorskip("numba")
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two numba threads")
    st, pairs, level, ux, uy = tank
    args = ("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81))
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = assemble(*args, delta=0.02).A
        numba.set_num_threads(2)
        two = assemble(*args, delta=0.02).A
    finally:
        numba.set_num_threads(before)
    assert _identical(one, two)


def test_reported_residual_is_the_true_residual(tank):
    st, pairs, level, ux, uy = tank
    s = assemble("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81),
                 delta=0.02)
    for method in ("bicgstab", "gmres", "direct", "numba-bicgstab"):
        x, info = solve_linear(s.A, s.b, settings=SolverSettings(method=method, rtol=1e-6))
        true = np.linalg.norm(s.b - s.A @ x) / np.linalg.norm(s.b)
        assert info.residual == pytest.approx(true, rel=1e-10)
        assert info.converged and info.iterations >= 1 and len(info.history) >= 1


def test_non_convergence_is_reported_not_hidden(tank):
    st, pairs, level, ux, uy = tank
    s = assemble("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81))
    _, info = solve_linear(s.A, s.b, settings=SolverSettings(method="bicgstab", maxiter=2,
                                                             fallback="none"))
    assert not info.converged and info.residual > 1e-8
    # the default fallback (GMRES, then LU) says that it was needed and what it reached
    x, info = solve_linear(s.A, s.b, settings=SolverSettings(method="bicgstab", maxiter=2))
    assert info.method.startswith("bicgstab+gmres") and info.iterations > 2
    assert info.residual == pytest.approx(np.linalg.norm(s.b - s.A @ x) / np.linalg.norm(s.b))


def test_wall_rows_reproduce_hydrostatic_pressure():
    sc = make_scene("hydrostatic", 12)
    model, st = sc.build(6)
    pairs = find_pairs(st.x, st.y, model.h)
    level = wall_levels(pairs.start, pairs.nbr, st.is_fluid, True)
    s = assemble("dg", pairs, st.vol, st.is_fluid, level, st.ux, st.uy, 1000.0, 0.01,
                 (0.0, -9.81))
    p = sc.exact_pressure(st.y)
    walls = level > 0
    r = (s.A @ p - s.b)[walls]
    assert np.max(np.abs(r)) < 1e-9 * 1000 * 9.81


def test_bad_solver_settings_are_clear_errors():
    with pytest.raises(ValueError, match="unknown solver method"):
        SolverSettings(method="sor")
    with pytest.raises(ValueError, match="rtol"):
        SolverSettings(rtol=0)


@pytest.mark.parametrize("gauge", [False, True])
def test_compiled_krylov_solvers_match_scipy(tank, gauge):
    st, pairs, level, ux, uy = tank
    s = assemble("dg", pairs, st.vol, st.is_fluid, level, ux, uy, 1000.0, 0.01, (0.0, -9.81),
                 delta=0.02)
    for ours, theirs in (("numba-bicgstab", "bicgstab"), ("numba-cg", "cg")):
        if ours == "numba-cg":     # CG needs a symmetric definite matrix: use A^T A
            A = (s.A.T @ s.A).tocsr()
            b = s.A.T @ s.b
        else:
            A, b = s.A, s.b
        x1, i1 = solve_linear(A, b, settings=SolverSettings(method=ours, rtol=1e-9),
                              mean_gauge=gauge)
        x2, i2 = solve_linear(A, b, settings=SolverSettings(method=theirs, rtol=1e-9),
                              mean_gauge=gauge)
        assert i1.converged and i2.converged, (ours, i1, i2)
        assert abs(i1.iterations - i2.iterations) <= max(2, 0.05 * i2.iterations)
        assert np.linalg.norm(x1 - x2) <= 1e-6 * np.linalg.norm(x2)
        assert len(i1.history) == i1.iterations and i1.history[-1] <= 1e-9
    with pytest.raises(ValueError, match="ilu"):
        SolverSettings(method="numba", preconditioner="ilu")


def test_initial_guess_extrapolates_linearly_in_time():
    from isph_teach.schemes.step import initial_guess as _initial_guess
    ws = {}
    p0, p1 = np.array([1.0, 2.0]), np.array([2.0, 2.5])
    assert _initial_guess(p0, 0.1, ws) is p0            # first step: nothing to go on
    # p(t) linear: a step half as long goes half as far
    assert np.allclose(_initial_guess(p1, 0.05, ws), [2.5, 2.75])
    assert np.array_equal(ws["p_prev"], p1) and ws["dt_prev"] == 0.05
    assert _initial_guess(p1, 0.1, None) is p1


def test_an_ilu_with_a_zero_pivot_is_a_clear_error_and_an_unconverged_study_row():
    import scipy.sparse as sp
    from isph_teach.studies.pressure_iterations import solve_counted
    A = sp.csr_matrix(np.array([[1.0, 1.0], [1.0, 1.0]]))       # singular: ILU has a zero pivot
    s = SolverSettings(method="bicgstab", preconditioner="ilu", maxiter=77, fallback="none")
    with pytest.raises(np.linalg.LinAlgError, match="ILU preconditioner could not be built.*"
                                                    "use preconditioner='jacobi'"):
        solve_linear(A, np.ones(2), settings=s)
    row = solve_counted(A, np.ones(2), None, s)
    assert row["iterations"] == 77 and row["converged"] is False and np.isnan(row["residual"])
    assert row["failure"] == "the ILU preconditioner could not be built"
    ok = solve_counted(sp.identity(2, format="csr"), np.ones(2), None, s)
    assert ok["converged"] and ok["failure"] == "" and ok["iterations"] <= 1


def test_an_ilu_that_cannot_be_built_falls_back_to_the_sparse_lu_in_a_run():
    """With the fallback (a run's default) a zero pivot of the ILU does not stop the solve:
    it goes to the sparse LU and says so; this system is singular (SuperLU's ILU pivots, so
    a small regular matrix does not make it fail), and is then reported unconverged, not
    raised: a run counts it as a PPE failure. (The regular case: SPHERIC Test 2, isph at
    H/dx 32 and a fixed 0.5 ms step with the ILU, t = 0.33 s, data/spheric2/fixed-dt.)"""
    import scipy.sparse as sp
    singular = sp.csr_matrix(np.array([[1.0, 1.0], [1.0, 1.0]]))
    s = SolverSettings(method="bicgstab", preconditioner="ilu")
    x, info = solve_linear(singular, np.array([1.0, 2.0]), settings=s)
    assert not info.converged and info.method == "bicgstab(ilu not built)+direct"


def test_the_predicted_system_names_the_system_the_pairs_and_the_moved_state():
    """build_pressure_system(..., with_pairs=True): the same system as without, the pairs at
    r* = r^n + dt u^n (eq. 1) and that moved copy, the given state left as it was."""
    scene = make_scene("dambreak", 8)
    scheme = make_scheme("delta-isph", **PAPER_ONLY).resolved(scene)
    model, state = scene.build(wall_layers_needed(scene.h, scene.dx, scheme.wall_reach))
    f = state.is_fluid
    state.ux[f], state.uy[f] = 0.3, -0.2
    x0 = state.x.copy()
    dt = 1e-3
    plain = build_pressure_system(state, model, scheme, dt)
    got = build_pressure_system(state, model, scheme, dt, with_pairs=True)
    system, pairs, moved = got
    assert got.system is system and got.pairs is pairs and got.state is moved
    assert (system.A != plain.A).nnz == 0 and np.array_equal(system.b, plain.b)
    assert np.array_equal(state.x, x0)                      # the given state is unchanged
    assert np.allclose(moved.x[f], x0[f] + dt * 0.3) and np.array_equal(moved.x[~f], x0[~f])
    assert pairs.n == moved.n and len(pairs.start) == moved.n + 1
