"""The matrix-free product of the pressure system (isph_teach.bench.matrix_free), measured
against the assembled one for issue 17, computes the same rows."""
import csv

import numpy as np
import pytest

from isph_teach.bench import matrix_free as mf


@pytest.mark.parametrize("scheme", ["delta-isph", "isph"])
def test_the_matrix_free_rows_are_the_assembled_rows(scheme):
    system, pairs, moved, eq = mf.dam_break_system(16, scheme)
    rows = mf.solved_rows(system, pairs, moved.is_fluid)
    assert len(rows) == moved.is_fluid.sum()        # every fluid row is solved at t = 0
    n = pairs.n
    p = np.where(system.fixed, 0.0, np.random.default_rng(3).standard_normal(n))
    out = np.full(n, np.nan)
    weights = mf.setup(pairs, moved.vol, eq.delta, rows)
    mf.apply(pairs, weights, moved.is_fluid, eq.delta, rows, p, out,
             [np.empty(3 * n), np.empty(2 * n)])
    exact = system.A @ p
    scale = np.max(np.abs(exact[rows]))
    assert np.max(np.abs(out[rows] - exact[rows])) < 1e-12 * scale
    assert np.isnan(np.delete(out, rows)).all()      # the other rows are left alone


def test_the_quick_suite_writes_its_table(tmp_path):
    from isph_teach.bench.__main__ import main
    assert main(["matrix-free", "--quick", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "matrix_free.csv") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    assert [int(r["threads"]) for r in rows][0] == 1
    for r in rows:
        assert float(r["max_relative_difference"]) < 1e-12
        assert float(r["csr_ms_per_step"]) > 0 and float(r["matrix_free_ms_per_step"]) > 0


def test_the_whole_product_is_the_matrix_product():
    system, pairs, moved, eq = mf.dam_break_system(16)
    p = np.random.default_rng(5).standard_normal(pairs.n)
    exact = system.A @ np.where(system.fixed, 0.0, p)
    got = mf.product(system, pairs, moved, eq.delta, p)
    assert np.max(np.abs(got - exact)) < 1e-12 * np.max(np.abs(exact))
    assembled, free = mf.bytes_per_product(system, pairs, moved)
    assert assembled == 12 * system.A.nnz and free > assembled
