"""The benchmark plumbing: the sweep helper with any executor, the stability bookkeeping."""
import concurrent.futures as cf

import pytest

from isph_teach.bench import stability
from isph_teach.bench.sweep import sweep

POINTS = [
    {"case": "a", "scene": "hydrostatic", "scheme": "delta-isph", "resolution": 8,
     "t_end": 0.05},
    {"case": "b", "scene": "hydrostatic", "scheme": "isph", "resolution": 8, "t_end": 0.05,
     "timestep": {"cfl": 0.1}},
    {"case": "bad", "scene": "hydrostatic", "scheme": "isph", "resolution": 8, "t_end": 0.05,
     "scheme_options": {"delta": 0.5}},      # delta on isph: a usage error, not a crash
]


def _check(rows):
    assert [r["case"] for r in rows] == ["a", "b", "bad"]
    assert rows[0]["status"] == rows[1]["status"] == "completed"
    assert rows[0]["steps"] > 0 and rows[1]["steps"] > rows[0]["steps"]
    assert rows[2]["status"] == "error" and "delta" in rows[2]["error"]


def test_sweep_with_a_thread_pool():
    with cf.ThreadPoolExecutor(max_workers=2) as ex:
        _check(sweep(POINTS, executor=ex))


def test_sweep_with_the_default_process_pool():
    _check(sweep(POINTS, max_workers=1))


def test_sweep_with_a_local_dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.Client(n_workers=1, threads_per_worker=1, processes=False) as client:
        _check(sweep(POINTS, executor=client.get_executor()))


def test_stability_points_and_limits():
    pts = stability.points()
    per_scheme = {s: sum(p["scheme"] == s for p in pts) for s in stability.SCHEMES}
    n_common = sum(len(v) for k, v in stability.SCANS.items() if k not in stability.DELTA_ONLY)
    n_delta = sum(len(stability.SCANS[k]) for k in stability.DELTA_ONLY)
    assert per_scheme["isph"] == per_scheme["brookshaw-isph"] == 3 * n_common
    assert per_scheme["delta-isph"] == 3 * (n_common + n_delta)
    both = [p for p in pts if p["parameter"] == "delta_at_cfl2"]
    assert all(p["timestep"] == {"cfl": 2.0} and "delta" in p["scheme_options"] for p in both)
    rows = [dict(case="c", scheme="s", parameter="cfl", value=v, bounded=b)
            for v, b in ((0.1, True), (0.5, True), (1.0, False), (2.0, False))]
    lim = stability.limits(rows)
    assert lim[0]["max_bounded_cfl"] == 0.5 and lim[0]["unbounded_cfl"] == [1.0, 2.0]
