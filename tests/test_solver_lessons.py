"""The numerics behind notebooks/05_ppe_iterations (isph_teach.studies.solver_lessons)."""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from isph_teach.pressure.system import AdjointPressureEquation
from isph_teach.solvers.linear import _preconditioner
from isph_teach.sph.neighbours import find_pairs
from isph_teach.studies import solver_lessons as sl


@pytest.fixture(scope="module")
def dambreak():
    return sl.dambreak_configurations(resolution=12, times=(1.5,))


def test_ilu_fill_uses_the_solvers_ilu(dambreak):
    _, configs = dambreak
    system = configs[0]["systems"]["dg+delta"]
    _, A = sl.active_block(system)
    v = np.random.default_rng(1).standard_normal(A.shape[0])
    mine = spla.spilu(A, drop_tol=sl.ILU_DROP_TOL, fill_factor=sl.ILU_FILL_FACTOR).solve(v)
    assert np.allclose(mine, _preconditioner(A, "ilu").matvec(v), rtol=1e-12, atol=0)
    n_ilu, n_lu, n_a = sl.ilu_fill(system)
    assert n_a < n_ilu <= n_lu * 1.05


def test_fixed_rows_decouple(dambreak):
    _, configs = dambreak
    s = configs[0]["systems"]["brookshaw"]
    act, A = sl.active_block(s)
    fixed = np.flatnonzero(s.fixed)
    full = s.A.tocsr()
    assert abs(full[fixed][:, act]).max() == 0 and abs(full[act][:, fixed]).max() == 0
    assert np.allclose(full[fixed][:, fixed].toarray(), np.eye(len(fixed)))


def test_lattice_checkerboard_null_for_dg_lifted_by_delta():
    k, raw = sl.lattice_symbols(resolution=12, delta=0.02, scaled=False)
    assert k[-1] == 1.0
    assert abs(raw["dg"][-1]) < 1e-9 * raw["dg"].max()
    assert raw["dg+delta"][-1] > 0.05 * raw["dg"].max()
    assert np.allclose(raw["dg+delta"], raw["dg"] + 0.02 * raw["delta term"], rtol=1e-10, atol=1e-9)
    spec = sl.lattice_spectrum(resolution=12, delta=0.02)
    assert np.sum(np.abs(spec["dg"]) < 1e-10) == 4          # the constant + three checkerboards
    assert np.sum(np.abs(spec["dg+delta"]) < 1e-10) == 1    # the constant only


def test_lattice_operator_is_the_package_assembly():
    mats, st, model = sl.lattice_operators(resolution=12, delta=0.05)
    pairs = find_pairs(st.x, st.y, model.h, model.kernel_code, model.periodic)
    z = np.zeros(st.n)
    A = AdjointPressureEquation(delta=0.05).assemble(
        pairs, st.vol, st.is_fluid, np.zeros(st.n, np.int64), z, z, 1.0, 1e-3, (0.0, 0.0)).A
    assert abs(A - mats["dg+delta"]).max() < 1e-12 * abs(A).max()


def test_roughness_of_checkerboard_and_constant():
    _, st, model = sl.lattice_operators(resolution=12)
    ix = np.floor(st.x / model.dx).astype(int)
    iy = np.floor(st.y / model.dx).astype(int)
    checker = (-1.0) ** (ix + iy)
    assert sl.nearest_neighbour_roughness(st, model, checker) == pytest.approx(2.0)
    assert sl.nearest_neighbour_roughness(st, model, np.ones(st.n)) == pytest.approx(0.0)
    stripes = (-1.0) ** ix
    assert sl.nearest_neighbour_roughness(st, model, stripes) == pytest.approx(1.0)


def test_cg_refused_on_a_wall_system(dambreak):
    _, configs = dambreak
    s = configs[0]["systems"]["dg"]
    assert not s.symmetric and "cg" not in sl.methods_for(s)
    with pytest.raises(ValueError, match="symmetric"):
        sl.solve(s, "cg", "jacobi")


def test_comparisons_on_synthetic_rows():
    rows = [dict(T=t, system=n, method="bicgstab", preconditioner="jacobi", iterations=i,
                 converged=True) for t, its in ((1.0, (100, 10, 20)), (2.0, (50, 20, 20)))
            for n, i in zip(sl.SYSTEM_NAMES, its)]
    assert sl.fewer_percent(rows, "bicgstab", "jacobi", "dg+delta") == pytest.approx(25.0)
    assert sl.ratio(rows, "bicgstab", "jacobi", "dg") == {1.0: 5.0, 2.0: 2.5}
    assert sl.orderings(rows, "bicgstab", "jacobi") == {
        1.0: "dg+delta < brookshaw < dg", 2.0: "brookshaw = dg+delta < dg"}


def test_jacobi_ordering_and_checkerboard_mode_on_the_dam_break(dambreak):
    result, configs = dambreak
    c = configs[0]
    its = {n: sl.solve(s, "bicgstab", "jacobi").iterations for n, s in c["systems"].items()}
    assert its["dg+delta"] < its["brookshaw"] < its["dg"]
    v, _ = sl.slowest_mode(c["systems"]["dg"])
    assert sl.nearest_neighbour_roughness(c["state"], result.model, v, c["dt"]) > 1.0
    v, _ = sl.slowest_mode(c["systems"]["dg+delta"])
    assert sl.nearest_neighbour_roughness(c["state"], result.model, v, c["dt"]) < 0.2
