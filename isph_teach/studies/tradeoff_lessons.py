r"""Numerics and pictures for the lesson on speed against accuracy
(notebooks/06_speed_vs_accuracy).

The committed trade-off suite (``isph-teach bench tradeoff``, :mod:`isph_teach.bench.tradeoff`)
ran every case and scheme with one setting at a time moved away from a base point (the
resolution, the CFL number, the pressure solver's relative tolerance) and wrote
``data/bench/tradeoff.csv``: error against the exact or experimental answer, wall time,
steps and mean pressure iterations per run. This module

* reads that file (:func:`read_csv`);
* picks the suite's own point dicts for chosen rows (:func:`select_points`, from
  :func:`isph_teach.bench.tradeoff.points`; the lesson runs them with
  :func:`isph_teach.bench.sweep.run_point` and scores them with
  :func:`isph_teach.bench.tradeoff.error_of`, as the suite does);
* compares live and stored rows (:func:`compare`): the error, the steps and the mean
  iterations are deterministic (the runs have no randomness), the wall time is not;
* tabulates what each knob buys (:func:`knob_effects`) and draws error against wall time
  with a Pareto front (:func:`plot_cases`).

It takes the suite's points, base resolutions and Pareto function as arguments rather than
importing :mod:`isph_teach.bench` (the layers of the package: studies and bench are side by
side and do not import each other).
"""
import csv
import math

import numpy as np

KEY = ("case", "scheme", "setting", "resolution", "cfl", "rtol")
NUMBERS = ("resolution", "cfl", "rtol", "error", "wall_seconds", "steps", "n_fluid",
           "ppe_iterations_mean")
MARKS = {"isph": "s", "delta-isph": "o", "brookshaw-isph": "^"}
COLOURS = {"isph": "tab:red", "delta-isph": "tab:blue", "brookshaw-isph": "tab:green"}


def read_csv(path):
    """(rows, header lines) of a trade-off CSV; numbers as floats (NaN where empty)."""
    with open(path) as fh:
        lines = fh.readlines()
    header = [ln[1:].strip() for ln in lines if ln.startswith("#")]
    rows = list(csv.DictReader([ln for ln in lines if not ln.startswith("#")]))
    for r in rows:
        for k in NUMBERS:
            v = r.get(k, "")
            r[k] = float(v) if v not in ("", "nan", None) else math.nan
    return rows, header


def key_of(row):
    """The identity of a run: (case, scheme, setting, resolution, cfl, rtol)."""
    return (row["case"], row["scheme"], row["setting"], float(row["resolution"]),
            float(row["cfl"]), float(row["rtol"]))


def select_points(points, keys):
    """The point dicts of ``points`` (e.g. ``isph_teach.bench.tradeoff.points()``) whose
    :func:`key_of` is in ``keys`` (tuples case, scheme, setting, resolution, cfl, rtol), in
    the order of ``keys``; a key with no point raises ValueError."""
    index = {key_of(p): p for p in points}
    out = []
    for k in keys:
        want = (k[0], k[1], k[2], float(k[3]), float(k[4]), float(k[5]))
        if want not in index:
            raise ValueError(f"the trade-off suite has no point {want}; see "
                             f"isph_teach.bench.tradeoff.points()")
        out.append(index[want])
    return out


def compare(live, stored):
    """One dict per live row: its stored twin's error, steps, iterations and wall time beside
    the live ones, and the relative differences (time: the ratio live / stored)."""
    index = {key_of(r): r for r in stored}
    out = []
    for r in live:
        s = index.get(key_of(r))
        if s is None:
            raise KeyError(f"no stored row for {key_of(r)}")
        err_l, err_s = float(r["error"]), float(s["error"])
        out.append(dict(key=key_of(r), status=r.get("status"), error_live=err_l,
                        error_stored=err_s, error_rel_diff=abs(err_l - err_s) / abs(err_s),
                        steps_live=int(r["steps"]), steps_stored=int(s["steps"]),
                        iterations_live=float(r["ppe_iterations_mean"]),
                        iterations_stored=float(s["ppe_iterations_mean"]),
                        iterations_rel_diff=abs(float(r["ppe_iterations_mean"])
                                                - float(s["ppe_iterations_mean"]))
                        / float(s["ppe_iterations_mean"]),
                        time_live=float(r["wall_seconds"]), time_stored=float(s["wall_seconds"]),
                        time_ratio=float(r["wall_seconds"]) / float(s["wall_seconds"])))
    return out


def knob_effects(rows, bases):
    """For every case and scheme, each non-base row against the base row (resolution =
    ``bases[case]``, the case's base resolution, e.g. ``{c: v["base"] for c, v in
    tradeoff.CASES.items()}``; "spheric2 H2" looks up "spheric2"; CFL 0.3, rtol 1e-8):
    dicts with the knob, its value, and the ratios of wall time, steps, mean iterations and
    error to the base's."""
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        base_res = bases[case.split()[0]]
        for scheme in dict.fromkeys(r["scheme"] for r in rows if r["case"] == case):
            q = [r for r in rows if r["case"] == case and r["scheme"] == scheme]
            base = [r for r in q if r["resolution"] == base_res and r["cfl"] == 0.3
                    and r["rtol"] == 1e-8]
            if not base:
                continue
            b = base[0]
            for r in q:
                if r is b or (r["resolution"] == base_res and r["cfl"] == 0.3
                              and r["rtol"] == 1e-8):
                    continue
                value = {"resolution": r["resolution"], "cfl": r["cfl"],
                         "rtol": r["rtol"]}[r["setting"]]
                out.append(dict(case=case, scheme=scheme, knob=r["setting"], value=value,
                                base=dict(resolution=base_res, cfl=0.3, rtol=1e-8)[r["setting"]],
                                time_ratio=r["wall_seconds"] / b["wall_seconds"],
                                steps_ratio=r["steps"] / b["steps"],
                                iterations_ratio=r["ppe_iterations_mean"]
                                / b["ppe_iterations_mean"],
                                error_ratio=r["error"] / b["error"]))
    return out


def plot_cases(rows, cases, front, live=(), figsize=None):
    """Error against wall time, one panel per case (at most three), a marker per scheme,
    the Pareto front of ``rows`` dashed (``front``: a function of a list of rows returning
    the front, e.g. ``isph_teach.bench.tradeoff.pareto``), live rows as open black-edged
    markers."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(cases), figsize=figsize or (3.2 * len(cases), 3.4),
                             squeeze=False)
    for ax, case in zip(axes[0], cases):
        q = [r for r in rows if r["case"] == case and np.isfinite(r["error"])]
        for scheme in MARKS:
            s = [r for r in q if r["scheme"] == scheme]
            if s:
                ax.plot([r["wall_seconds"] for r in s], [r["error"] for r in s], MARKS[scheme],
                        color=COLOURS[scheme], alpha=0.75, label=scheme)
        f = front(q)
        ax.plot([r["wall_seconds"] for r in f], [r["error"] for r in f], "k--", lw=0.9,
                label="Pareto front")
        lv = [r for r in live if r["case"] == case and np.isfinite(float(r["error"]))]
        for r in lv:
            ax.plot(float(r["wall_seconds"]), float(r["error"]), MARKS[r["scheme"]], ms=11,
                    mfc="none", mec="k", mew=1.0)
        if lv:
            ax.plot([], [], "o", ms=9, mfc="none", mec="k", label="recomputed here")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(case, fontsize=10)
        ax.set_xlabel("wall time [s]")
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel("error")
    fig.tight_layout()
    return fig
