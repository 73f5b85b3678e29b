r"""Iterations of the pressure systems on the same particle configurations (the paper's
"30 % fewer iterations" claim, measured on SPHERIC Test 2 configurations).

The paper: "for the same target error, the D-G+ operator requires on average 30 % fewer
iterations [than the Brookshaw one] on this dam break case". Here each saved configuration
(a snapshot: positions, velocities, pressure at t_n) is pushed through steps 1-3 of
:func:`isph_teach.schemes.advance` - r* = r + dt u, neighbours at r*,
u* = u + dt (nu L{u} + g) - and the three systems are assembled at r*:

* ``dg``        : -D-{M_f G+{p}} = -(rho/dt) D-{u*}  (isph, eq. 3);
* ``dg+delta``  : the same with the implicit delta term, delta = 0.02 (delta-isph, eq. 11);
* ``brookshaw`` : -L{p} = -(rho/dt) D-_f{u*}, p = 0 on free-surface particles (div r < 1.5).

Each is solved with the *same* Krylov method, preconditioner and relative tolerance
(||b - A p|| / ||b|| <= rtol), from the same initial guess (zero, and the snapshot's
pressure as a warm start). With walls (Adami rows) none of the systems is symmetric, so the
natural choice of every scheme is BiCGSTAB; GMRES(50) is the second method counted.
"""
import csv
import json
import math
import os

import numpy as np

from ..schemes import build_pressure_system, make_scheme
from ..schemes.timestep import TimeStepRule
from ..simulation.loop import time_step
from ..solvers.linear import SolverSettings, solve_linear
from ..sph.state import State

SYSTEMS = (("dg", 0.0), ("dg+delta", 0.02), ("brookshaw", 0.0))
# ILU (drop 1e-5, fill 20, linear_solvers.py) is close to an exact factorisation here: it
# converges in one or two iterations for every system and says little about the operators
METHODS = (("bicgstab", "jacobi"), ("gmres", "jacobi"), ("bicgstab", "ilu"))


def snapshot_state(snapshot, model):
    """A State from a snapshot (dict of arrays; particle volumes dx^2)."""
    f = snapshot["kind"] == 0
    return State(snapshot["x"].copy(), snapshot["y"].copy(), snapshot["ux"].copy(),
                 snapshot["uy"].copy(), snapshot["p"].copy(), f.copy(),
                 np.full(len(f), model.dx ** 2))


def systems_at(snapshot, model, dt, free_surface_threshold=1.5):
    """{system name: PressureSystem} for one snapshot (dict of arrays) advanced by dt,
    through steps 1-3 of the schemes themselves (:func:`schemes.build_pressure_system`;
    no eq. (8) term, so the three systems share u*), and the snapshot's pressure."""
    st = snapshot_state(snapshot, model)
    out = {name: build_pressure_system(st, model, cfg, dt)
           for name, cfg in _configs(free_surface_threshold).items()}
    return out, st.p


def _configs(threshold):
    return {"dg": make_scheme("isph", free_surface_threshold=threshold),
            "dg+delta": make_scheme("delta-isph", delta=SYSTEMS[1][1], alpha=0.0,
                                    free_surface_threshold=threshold),
            "brookshaw": make_scheme("brookshaw-isph", free_surface_threshold=threshold)}


def solve_counted(A, b, x0, settings):
    """One solve of the study: dict(iterations, residual, converged, failure). A solve whose
    preconditioner cannot be built (an ILU with a zero pivot) counts ``settings.maxiter``
    iterations, unconverged, with NaN residual and the reason in ``failure``."""
    try:
        with np.errstate(all="ignore"):          # a diverging BiCGSTAB overflows
            _, info = solve_linear(A, b, x0=x0, settings=settings)
    except np.linalg.LinAlgError as exc:
        return dict(iterations=settings.maxiter, residual=math.nan, converged=False,
                    failure=str(exc).split(" (")[0])
    return dict(iterations=info.iterations, residual=info.residual,
                converged=info.converged, failure="")


def iteration_study(result, times=None, rtol=1e-8, maxiter=5000):
    """Rows (dict) of iteration counts for every system x solver x initial guess at the
    snapshots of ``result`` (all but t = 0 by default). At most ``maxiter`` iterations per
    solve (GMRES: maxiter / 50 restart cycles); an unconverged solve counts its maxiter, and
    so does a solve whose preconditioner could not be built (an ILU with a zero pivot: row
    ``converged`` False, ``residual`` NaN, ``failure`` the reason; empty otherwise)."""
    rule = TimeStepRule()
    model = result.model
    rows = []
    snaps = [s for s in result.snapshots if float(s["t"]) > 0]
    if times is not None:
        snaps = [min(result.snapshots, key=lambda s: abs(float(s["t"]) - t)) for t in times]
    for snap in snaps:
        dt = time_step(snapshot_state(snap, model), model, rule)
        systems, p_old = systems_at(snap, model, dt)
        for name, sysm in systems.items():
            for method, prec in METHODS:
                # scipy counts GMRES's maxiter in restart cycles of 50
                cap = max(maxiter // 50, 1) if method == "gmres" else maxiter
                s = SolverSettings(method=method, preconditioner=prec, rtol=rtol,
                                   maxiter=cap, record_history=False, fallback="none")
                for guess in ("zero", "warm"):
                    x0 = None if guess == "zero" else np.where(sysm.fixed, 0.0, p_old)
                    rows.append(dict(config_from=result.scheme.name, t=float(snap["t"]),
                                     system=name, method=method, preconditioner=prec,
                                     guess=guess, **solve_counted(sysm.A, sysm.b, x0, s),
                                     n=int(sysm.A.shape[0]), nnz=int(sysm.A.nnz)))
    return rows


def summarise(rows):
    """Mean and median iterations per (system, method, preconditioner, guess), how many
    solves did not converge, and the ratio dg / brookshaw and dg+delta / brookshaw of the
    per-configuration counts (mean and median).

    An unconverged solve counts at its iteration cap (``solve_counted``), so one of them
    dominates a mean; the medians and ``*_unconverged`` say how much to trust it."""
    out = {}
    keys = sorted({(r["method"], r["preconditioner"], r["guess"]) for r in rows})
    for key in keys:
        sel = [r for r in rows if (r["method"], r["preconditioner"], r["guess"]) == key]
        by = {}
        for r in sel:
            by.setdefault(r["system"], {})[(r["config_from"], r["t"])] = r
        entry = {}
        for name in by:
            its = [r["iterations"] for r in by[name].values()]
            entry[f"{name}_iterations_mean"] = float(np.mean(its))
            entry[f"{name}_iterations_median"] = float(np.median(its))
            entry[f"{name}_unconverged"] = int(sum(not r["converged"] for r in by[name].values()))
        if "brookshaw" in by:
            for name in ("dg", "dg+delta"):
                common = sorted(set(by[name]) & set(by["brookshaw"]))
                ratio = [by[name][c]["iterations"] / max(by["brookshaw"][c]["iterations"], 1)
                         for c in common]
                entry[f"{name}_over_brookshaw_mean_ratio"] = float(np.mean(ratio))
                entry[f"{name}_over_brookshaw_median_ratio"] = float(np.median(ratio))
                entry[f"{name}_fewer_iterations_than_brookshaw_percent"] = float(
                    100.0 * (1.0 - np.mean([by[name][c]["iterations"] for c in common])
                             / np.mean([by["brookshaw"][c]["iterations"] for c in common])))
        out["/".join(key)] = entry
    return out


def write_ppe_study(results, out, rtol=1e-8, times=None):
    """Run :func:`iteration_study` on the snapshots of every result (default: those nearest
    t = 1, 2, ... s); write ppe_study.csv (one row per solve) and ppe_study.json."""
    if times is None:
        t_end = min(r.probes["t"][-1] for r in results)
        times = list(np.arange(1.0, t_end + 1e-9, 1.0)) or [t_end]
    rows = []
    for r in results:
        rows += iteration_study(r, times=times, rtol=rtol)
    if not rows:
        raise ValueError("no snapshots to study")
    os.makedirs(out, exist_ok=True)
    csv_path = os.path.join(out, "ppe_study.csv")
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    js = os.path.join(out, "ppe_study.json")
    with open(js, "w") as fh:
        json.dump({"rtol": rtol, "configurations": len({(r["config_from"], r["t"])
                                                         for r in rows}),
                   "summary": summarise(rows)}, fh, indent=2)
    return [os.path.abspath(csv_path), os.path.abspath(js)]
