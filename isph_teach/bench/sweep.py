"""Run a grid of simulations through any ``concurrent.futures.Executor``.

>>> from isph_teach.bench.sweep import sweep
>>> rows = sweep([{"scene": "hydrostatic", "scheme": "isph", "resolution": 12,
...                "t_end": 0.2}], max_workers=2)                          # doctest: +SKIP

By default the points run in a process pool, one run per worker process, each worker with
one numba thread and one BLAS thread (two busy processes on a 2-core machine, each asking
for 2 threads, make every parallel loop and every BLAS call wait for a free core: measured
at about 10 ms per numba loop call and 2.4 ms per dot product). Any
executor works unchanged — for a cluster, a dask.distributed client gives one:
``sweep(points, executor=Client(...).get_executor())``. Points are plain dicts, so they
travel to any worker; each result row is a plain dict of numbers and strings.
"""
import concurrent.futures as cf
import multiprocessing
import os
import time
import traceback


SINGLE_THREAD_ENV = {"NUMBA_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
# the numba threads of each run in the pool (a suite's machine.json says so: machine.describe)
RUN_THREADS = int(SINGLE_THREAD_ENV["NUMBA_NUM_THREADS"])


def run_point(point):
    """Run one point; never raises: a failure is a row with ``status`` = "failed".

    Keys: scene, scheme, resolution, t_end, and optionally params (scene parameters),
    scheme_options, solver (SolverSettings fields), timestep (TimeStepRule fields),
    max_ppe_failures, snapshot_every, max_speed_factor; any other key (labels such as
    ``case``) is copied to the row untouched."""
    from ..simulation.errors import SimulationError
    from ..solvers.linear import SolverSettings
    from ..schemes import make_scheme
    from ..simulation.loop import run
    from ..schemes.timestep import TimeStepRule
    p = dict(point)
    row = dict(point)
    try:
        solver = SolverSettings(**p.pop("solver", {}))
        scheme = make_scheme(p.pop("scheme"), solver=solver, **p.pop("scheme_options", {}))
        rule = TimeStepRule(**p.pop("timestep", {}))
        t0 = time.perf_counter()
        run_options = {k: p[k] for k in ("max_ppe_failures", "snapshot_every",
                                         "max_speed_factor") if k in p}
        result = run(p["scene"], scheme, resolution=p["resolution"], t_end=p["t_end"],
                     timestep=rule, params=p.get("params", {}), **run_options)
        row.update(result.summary())
        row["max_kinetic_energy"] = max(result.diagnostics["kinetic_energy"])
        row["elapsed_seconds"] = time.perf_counter() - t0
    except SimulationError as exc:
        row.update(status="failed", error=str(exc))
    except (ValueError, RuntimeError) as exc:
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # keep the sweep going; the row says what happened
        row.update(status="error", error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=3))
    return row


def stop_pool(executor):
    """Cancel what a process pool has not started and end the worker processes now
    (``shutdown`` alone waits for the running points, which can take many minutes)."""
    procs = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    # the pool's own management thread reaps the workers too: a join that loses that race
    # returns before the process object knows it has ended, so wait until it does
    deadline = time.monotonic() + 10.0
    for proc in procs:
        proc.join(timeout=max(deadline - time.monotonic(), 0.0))
    while any(proc.is_alive() for proc in procs) and time.monotonic() < deadline:
        time.sleep(0.01)


def sweep(points, executor=None, max_workers=None, progress=None, worker=run_point):
    """Run ``points`` (dicts for ``worker``) and return their rows, in order.

    executor: a ``concurrent.futures.Executor`` (default: a spawn process pool with
    ``max_workers`` workers, each single-threaded). ``progress(i, n, row)`` is called as
    rows arrive. ``worker``: the function that turns a point into a row (default
    :func:`run_point`); a module-level function, so that a process pool can send it.
    """
    points = list(points)
    own = executor is None
    saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    if own:
        os.environ.update(SINGLE_THREAD_ENV)     # inherited by the spawned workers
        executor = cf.ProcessPoolExecutor(max_workers=max_workers,
                                          mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {executor.submit(worker, p): i for i, p in enumerate(points)}
        rows = [None] * len(points)
        for done, fut in enumerate(cf.as_completed(futures), 1):
            i = futures[fut]
            rows[i] = fut.result()
            if progress is not None:
                progress(done, len(points), rows[i])
        return rows
    except BaseException:          # Ctrl-C or a failed point: no worker may run on
        if own:
            stop_pool(executor)
        raise
    finally:
        if own:
            executor.shutdown()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
