"""PPE suite: iterations and time to a relative tolerance for each pressure system and
solver, on the same particle configurations.

A configuration is the state of a run at a chosen time (dambreak at resolution 32, T = 1.5,
by default; the run is repeated here, it is deterministic). On it we assemble, for the
same predicted velocity:

* ``D-G+``        the isph system (eq. 3), delta = 0;
* ``D-G+ +delta`` the delta-isph system (eqs. 11-12), delta = 0.02;
* ``Brookshaw``   the brookshaw-isph system (p = 0 on detected surface particles).

and solve each with {cg (symmetric systems only), bicgstab, gmres, numba} x {jacobi,
two-level, ilu} at rtol = 1e-4, 1e-6, 1e-8, and, when pyamg is installed, with scipy's
BiCGSTAB preconditioned by one V-cycle of pyamg's smoothed aggregation (its set-up, which
a time loop pays every step unless it reuses a stale hierarchy, included in the time),
from a zero initial guess and without the GMRES/LU fallback (a run starts from the last pressure, which flatters every
method alike). Time = best of ``repeats`` solves; ILU's factorisation is included. CG is
only valid for symmetric definite systems; where it fails, the row says so.
"""
import os
import time

import numpy as np

CONFIGS = {
    "dambreak-T1.5": dict(scene="dambreak", resolution=32, T=1.5),
}
def systems():
    """{label: (scheme name, options)}: every registered scheme's own system."""
    from ..schemes import SCHEMES
    return {name: (name, {}) for name in SCHEMES}
METHODS = ("cg", "bicgstab", "gmres", "numba")
PRECONDITIONERS = ("jacobi", "two-level", "ilu")
RTOLS = (1e-4, 1e-6, 1e-8)
COLUMNS = ("config", "system", "n", "nnz", "symmetric", "method", "preconditioner", "rtol",
           "iterations", "residual", "converged", "seconds")


def configuration(name):
    """(state, model, dt) of a named configuration."""
    import math
    from ..scenes import make_scene
    from ..simulation.loop import run
    c = CONFIGS[name]
    scene = make_scene(c["scene"], c["resolution"])
    t = c["T"] / math.sqrt(2 * scene.g / scene.column_width)
    r = run(scene, "delta-isph", t_end=t)
    return r.state, r.model, r.history[-1].dt


def measure(config, repeats=2, methods=METHODS, preconditioners=PRECONDITIONERS,
            rtols=RTOLS, with_pyamg=True):
    from ..solvers.linear import SolverSettings, solve_linear
    from ..schemes import build_pressure_system, make_scheme
    state, model, dt = configuration(config)
    rows = []
    for system_name, (scheme, opts) in systems().items():
        sys_ = build_pressure_system(state, model, make_scheme(scheme, **opts), dt)
        A, b = sys_.A, sys_.b
        for method in methods:
            if method == "cg" and not sys_.symmetric:
                continue      # CG assumes a symmetric matrix; with wall rows it is not
            for pre in preconditioners:
                if method == "numba" and pre == "ilu":
                    continue
                for rtol in rtols:
                    settings = SolverSettings(method=method, preconditioner=pre, rtol=rtol,
                                              maxiter=3000, record_history=False,
                                              fallback="none")
                    best = np.inf
                    for _ in range(repeats):
                        t0 = time.perf_counter()
                        _, info = solve_linear(A, b, settings=settings,
                                               symmetric=sys_.symmetric,
                                               aggregates=sys_.aggregates)
                        best = min(best, time.perf_counter() - t0)
                    rows.append(dict(config=config, system=system_name, n=A.shape[0],
                                     nnz=A.nnz, symmetric=sys_.symmetric, method=info.method,
                                     preconditioner=pre, rtol=rtol,
                                     iterations=info.iterations, residual=info.residual,
                                     converged=info.converged, seconds=best))
                    if not info.converged:
                        break      # tighter tolerances will not converge either
        if with_pyamg:
            rows += _pyamg_rows(config, system_name, sys_, rtols, repeats)
    return rows


def _pyamg_rows(config, system_name, sys_, rtols, repeats):
    """scipy BiCGSTAB + pyamg smoothed-aggregation V-cycle (nothing if pyamg is absent)."""
    try:
        import pyamg
    except ImportError:
        return []
    import scipy.sparse.linalg as spla
    A, b = sys_.A.tocsr(), sys_.b
    bn = float(np.linalg.norm(b))
    rows = []
    for rtol in rtols:
        best, its, res = np.inf, 0, np.inf
        for _ in range(repeats):
            count = [0]
            t0 = time.perf_counter()
            ml = pyamg.smoothed_aggregation_solver(A, symmetry="nonsymmetric", max_coarse=200)
            x, flag = spla.bicgstab(A, b, rtol=rtol, atol=0.0, maxiter=3000,
                                    M=ml.aspreconditioner(cycle="V"),
                                    callback=lambda xk: count.__setitem__(0, count[0] + 1))
            best = min(best, time.perf_counter() - t0)
            its, res = count[0], float(np.linalg.norm(b - A @ x)) / bn
        rows.append(dict(config=config, system=system_name, n=A.shape[0], nnz=A.nnz,
                         symmetric=sys_.symmetric, method="bicgstab",
                         preconditioner="pyamg-sa", rtol=rtol, iterations=its,
                         residual=res, converged=bool(flag == 0 and res <= 10 * rtol),
                         seconds=best))
    return rows


def plot(rows, path):
    import matplotlib.pyplot as plt
    systems = list(dict.fromkeys(r["system"] for r in rows))
    fig, axes = plt.subplots(1, len(systems), figsize=(4.6 * len(systems), 3.8), sharey=True,
                             squeeze=False)
    for ax, name in zip(axes[0], systems):
        for key in dict.fromkeys((r["method"], r["preconditioner"]) for r in rows
                                 if r["system"] == name):
            q = [r for r in rows if r["system"] == name and (r["method"], r["preconditioner"])
                 == key and r["converged"]]
            if q:
                ax.plot([r["rtol"] for r in q], [r["seconds"] * 1e3 for r in q], "o-",
                        label=f"{key[0]} + {key[1]}", ms=4)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.set_xlabel("relative tolerance")
        ax.set_title(name, fontsize=10)
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel("solve time [ms] (converged only)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(args):
    from .machine import describe
    from .results import header, write_csv, write_machine
    os.makedirs(args.out, exist_ok=True)
    machine = describe()     # before the runs: the code they ran
    rows = []
    configs = list(CONFIGS)
    for config in configs:
        kw = dict(rtols=(1e-4, 1e-8), methods=("bicgstab", "numba"),
                  preconditioners=("jacobi", "two-level"), repeats=1,
                  with_pyamg=False) if args.quick else {}
        rows += measure(config, **kw)
    path = write_csv(os.path.join(args.out, "ppe.csv"), COLUMNS, rows,
                     header("ppe suite", machine, args.argv,
                            "zero initial guess; best of 2 solves"))
    plot(rows, os.path.join(args.out, "ppe.png"))
    write_machine(args.out, machine)
    for name in systems():
        q = [r for r in rows if r["system"] == name and r["rtol"] == 1e-8 and r["converged"]]
        if q:
            best = min(q, key=lambda r: r["seconds"])
            print(f"{name:<12} fastest to 1e-8: {best['method']} + {best['preconditioner']}, "
                  f"{best['iterations']} iterations, {best['seconds'] * 1e3:.1f} ms")
    print(f"wrote {path} and ppe.png")
    return 0
