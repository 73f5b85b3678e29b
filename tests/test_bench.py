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


def test_stop_pool_ends_a_running_worker_at_once():
    import multiprocessing
    import time

    from isph_teach.bench.sweep import stop_pool
    ex = cf.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    busy = ex.submit(time.sleep, 60)
    time.sleep(0.5)
    procs = list(ex._processes.values())
    assert procs and all(p.is_alive() for p in procs)
    t0 = time.perf_counter()
    stop_pool(ex)
    assert not any(p.is_alive() for p in procs) and time.perf_counter() - t0 < 15
    assert not (busy.done() and busy.exception() is None)   # it never completed normally


def test_sweep_with_a_local_dask_cluster():
    # a real cluster: a scheduler and one worker process on the loopback interface
    import distributed
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        _check(sweep(POINTS, executor=client.get_executor()))


def test_stability_points_and_limits():
    pts = stability.points()
    full = [c for c in stability.CASES if "scans" not in stability.CASES[c]]
    per_scheme = {s: sum(p["scheme"] == s and p["case"] in full for p in pts)
                  for s in stability.SCHEMES}
    n_common = sum(len(v) for k, v in stability.SCANS.items() if k not in stability.DELTA_ONLY)
    n_delta = sum(len(stability.SCANS[k]) for k in stability.DELTA_ONLY)
    assert per_scheme["isph"] == per_scheme["brookshaw-isph"] == len(full) * n_common
    assert per_scheme["delta-isph"] == len(full) * (n_common + n_delta)
    # the wall-impact case: its resolution axis 16-128 to T = 8, without isph, on its tank
    wall = [p for p in pts if p["case"] == "wall-impact"]
    assert {p["parameter"] for p in wall} == {"resolution"} and {p["scheme"] for p in wall} \
        == {"delta-isph", "brookshaw-isph"}
    assert sorted({p["resolution"] for p in wall}) == [16, 24, 32, 48, 64, 96, 128]
    assert all(p["params"]["aspect"] == 0.5 and p["t_end"] == pytest.approx(1.399, abs=1e-3)
               for p in wall)
    both = [p for p in pts if p["parameter"] == "delta_at_cfl2"]
    assert all(p["timestep"] == {"cfl": 2.0} and "delta" in p["scheme_options"] for p in both)
    rows = [dict(case="c", scheme="s", parameter="cfl", value=v, bounded=b)
            for v, b in ((0.1, True), (0.5, True), (1.0, False), (2.0, False))]
    lim = stability.limits(rows)
    assert lim[0]["max_bounded_cfl"] == 0.5 and lim[0]["unbounded_cfl"] == [1.0, 2.0]
    # a scheme a case does not run gets no entry for that case
    rows.append(dict(case="w", scheme="t", parameter="resolution", value=16.0, bounded=True))
    assert [(e["case"], e["scheme"]) for e in stability.limits(rows)] == [("c", "s"), ("w", "t")]


def test_tradeoff_scores_each_spheric2_probe_and_its_pareto_front():
    from isph_teach.bench import tradeoff
    done = dict(case="spheric2", scheme="delta-isph", status="completed", wall_seconds=10.0,
                H2={"rms_error": 0.05}, P3={"rms_error": 900.0})
    slow = dict(done, wall_seconds=20.0, H2={"rms_error": 0.04}, P3={"rms_error": 1000.0})
    failed = dict(case="spheric2", scheme="isph", status="failed", wall_seconds=5.0)
    tg = dict(case="taylor-green", scheme="isph", status="completed", decay_error=0.1)
    rows = tradeoff.expand([done, slow, failed, tg])
    assert [r["case"] for r in rows] == ["spheric2 H2", "spheric2 P3"] * 3 + ["taylor-green"]
    for r in rows:
        r["error"] = tradeoff.error_of(r)
    errors = [r["error"] for r in rows]
    assert errors[:4] == [0.05, 900.0, 0.04, 1000.0] and errors[-1] == 0.1
    assert all(e != e for e in errors[4:6])       # the failed run has no error (NaN)
    h2 = tradeoff.pareto([r for r in rows if r["case"] == "spheric2 H2"])
    p3 = tradeoff.pareto([r for r in rows if r["case"] == "spheric2 P3"])
    assert [r["wall_seconds"] for r in h2] == [10.0, 20.0]   # slower but better on H2
    assert [r["wall_seconds"] for r in p3] == [10.0]          # slower and worse on P3
