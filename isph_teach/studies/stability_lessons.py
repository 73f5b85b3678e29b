r"""Bounded is not correct: the runs of a stability scan judged against the exact answer
(the lesson notebooks/07_stability_at_the_extremes).

A row of the stability scan (``isph-teach bench stability``; one run, a plain dict) says
whether the run was **bounded**: it reached its end time with no NaN, no particle out of
the domain, no runaway speed, fewer than five unconverged pressure solves, and a kinetic
energy below the case's energy scale :math:`E = \rho A U^2` (``bounded``, ``reason``,
``energy_ratio`` = largest kinetic energy / E; :func:`isph_teach.bench.stability.classify`).
:func:`judge` adds whether it was also **correct**: its error against the case's exact or
reference answer (``error_value``) below a stated threshold and, for the tank at rest, its
fluid nearly at rest. The thresholds are :data:`CORRECT`:

* ``hydrostatic``: the RMS pressure error against :math:`\rho g (H - y)`, over
  :math:`\rho g H`, below 3 %, and the RMS fluid speed below 1 % of
  :math:`U = \sqrt{gH}` at every step. The scan keeps the largest kinetic energy of the
  run, :math:`\max_t \tfrac12 \rho \sum_i \omega_i |u_i|^2`, so the RMS speed at that moment
  is :math:`U \sqrt{2\,\mathrm{energy\_ratio}}` (:func:`rms_speed_fraction`);
* ``dambreak``: the surge front within 0.15 column widths of Koshizuka & Oka's MPS front
  (``front_vs_mps_max_abs_dZ``; the front runs out from Z = 1 to about 4 in that window);
* ``taylor-green``: the peak speed within 5 % of the exact decay ``exp(-8 pi^2 nu t)``
  (``decay_error``);
* ``wall-impact`` (the dam break against a wall, to T = 8, past the jet's re-entry): no
  reference answer covers the whole run, so the volume the fluid fills, which no scheme
  should change: ``|volume_change|`` below 2 %.

An error is judged by its size, ``|error_value|``.

The thresholds are a choice, stated so that it can be argued with; the point of the
lesson is that *some* such test is needed, because the bounded test alone accepts runs
that are plainly wrong.

:func:`verdict_table` prints rows; :func:`scan_figure` draws a whole scan (the CFL scan of
every case and scheme, and delta-isph's delta scans at CFL 0.3 and CFL 2) as two compact
maps coloured by verdict.
"""
import math

from ..simulation.diagnostics import energy_scale


CORRECT = {
    "hydrostatic": {"error": 0.03, "rms_speed": 0.01,
                    "text": "pressure error < 3 % of rho g H and RMS speed < 1 % of "
                            "sqrt(g H) at every step"},
    "dambreak": {"error": 0.15,
                 "text": "surge front within 0.15 column widths of the MPS front"},
    "taylor-green": {"error": 0.05, "text": "peak speed within 5 % of the exact decay"},
    "wall-impact": {"error": 0.02, "text": "volume within 2 % of the initial one"},
}
UNBOUNDED, WRONG, RIGHT = "unbounded", "bounded, not correct", "bounded and correct"
VERDICTS = (UNBOUNDED, WRONG, RIGHT)
COLOURS = {UNBOUNDED: "#d62728", WRONG: "#ff9f1c", RIGHT: "#2ca02c"}


def rms_speed_fraction(energy_ratio):
    r"""RMS fluid speed over the velocity scale U when the kinetic energy is
    ``energy_ratio`` x :math:`\rho A U^2`: :math:`\sqrt{2\,\mathrm{ratio}}`."""
    if energy_ratio is None or not math.isfinite(float(energy_ratio)):
        return math.nan
    return math.sqrt(2.0 * max(float(energy_ratio), 0.0))


def _number(row, key):
    v = row.get(key)
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def judge(row, thresholds=None):
    """A copy of ``row`` (a classified scan row: case, bounded, reason, error_value,
    energy_ratio) with ``correct`` (bool), ``verdict`` (one of VERDICTS) and ``why``
    (what failed, '' for a correct run). A bounded run whose error is not known (NaN) is
    not called correct."""
    limits = (thresholds or CORRECT)[row["case"]]
    out = dict(row)
    bounded = row["bounded"] in (True, "True")
    out["bounded"] = bounded
    out["rms_speed_fraction"] = rms_speed_fraction(_number(row, "energy_ratio"))
    if not bounded:
        out.update(correct=False, verdict=UNBOUNDED, why=str(row.get("reason", "")),
                   speed_failed=False)
        return out
    why = []
    err = _number(row, "error_value")
    if not abs(err) < limits["error"]:     # NaN fails too
        why.append(f"error {err:.3g} >= {limits['error']:g}")
    out["speed_failed"] = ("rms_speed" in limits
                           and not out["rms_speed_fraction"] < limits["rms_speed"])
    if out["speed_failed"]:
        why.append(f"RMS speed {100 * out['rms_speed_fraction']:.2g} % of U "
                   f">= {100 * limits['rms_speed']:g} %")
    out["correct"] = not why
    out["verdict"] = RIGHT if not why else WRONG
    out["why"] = "; ".join(why)
    return out


ERROR_KEYS = {"hydrostatic": "hydrostatic_error", "dambreak": "front_vs_mps_max_abs_dZ",
              "taylor-green": "decay_error", "wall-impact": "volume_change"}


def rms_speed_series(result):
    """(t, RMS fluid speed / U) at every step of a run, from its kinetic energy."""
    import numpy as np
    m, s = result.model, result.state
    u = m.speed_scale
    ke = np.asarray(result.diagnostics["kinetic_energy"], float)
    return (np.asarray(result.diagnostics["t"], float),
            np.sqrt(2.0 * ke / (m.rho * s.n_fluid * m.dx ** 2)) / u)


def row_from_result(result, case=None, failure=None):
    """A judged scan row from a :class:`~isph_teach.simulation.result.Result` (a completed
    run, or ``exc.result`` of a SimulationError with ``failure`` its message), with the
    same bounded test as the scan: completed and the largest kinetic energy below
    rho A U^2, U the larger of the scene's velocity scale and sqrt(pressure scale / rho)."""
    case = case or result.scene.name
    ratio = max(result.diagnostics["kinetic_energy"]) / energy_scale(result.model,
                                                                     result.state.n_fluid)
    row = dict(case=case, scheme=result.scheme.name, parameter="", value=math.nan,
               energy_ratio=ratio, error_value=math.nan, reason="")
    if failure is not None:
        row.update(bounded=False, reason=str(failure))
    else:
        summary = result.summary()
        row["error_value"] = summary.get(ERROR_KEYS.get(case, ""), math.nan)
        row["bounded"] = bool(ratio <= 1.0)
        if not row["bounded"]:
            row["reason"] = f"kinetic energy {ratio:.3g} E"
    return judge(row)


def verdict_table(rows):
    """Lines of text, one per row: scheme, the scanned value, bounded, correct, error and
    RMS speed (rounded), and why a run is not correct."""
    lines = [f"{'scheme':<15} {'parameter':<14} {'value':>6}  {'bounded':<8} {'correct':<8} "
             f"{'error':>7} {'u_rms/U':>8}  why not"]
    for r in rows:
        err = _number(r, "error_value")
        u = r.get("rms_speed_fraction", math.nan)
        lines.append(f"{r['scheme']:<15} {r['parameter']:<14} {float(r['value']):>6g}  "
                     f"{str(r['bounded']):<8} {str(r['correct']):<8} "
                     f"{'-' if math.isnan(err) else f'{err:.4f}':>7} "
                     f"{'-' if math.isnan(u) else f'{u:.4f}':>8}  {r['why'][:60]}")
    return lines


def counts(rows):
    """[(case, scheme, runs, bounded, correct)] over all the rows of each case and scheme."""
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        for scheme in dict.fromkeys(r["scheme"] for r in rows):
            mine = [r for r in rows if r["case"] == case and r["scheme"] == scheme]
            if mine:
                out.append((case, scheme, len(mine), sum(r["bounded"] for r in mine),
                            sum(r["correct"] for r in mine)))
    return out


def _cell_text(r):
    if r["verdict"] == UNBOUNDED:
        return "x"
    err = _number(r, "error_value")
    text = "?" if math.isnan(err) else f"{err:.2g}"
    return text + ("*" if r.get("speed_failed") else "")


def status_map(ax, rows, row_labels, columns, title):
    """Draw one map on ``ax``: ``row_labels`` is a list of (label, predicate(row)) and
    ``columns`` the scanned values; each cell is the row that matches both, coloured by its
    verdict and labelled with its error ('x': unbounded); no run, no cell."""
    ax.set_xlim(-0.5, len(columns) - 0.5)
    ax.set_ylim(len(row_labels) - 0.5, -0.5)
    drawn = 0
    for i, (_, match) in enumerate(row_labels):
        for j, v in enumerate(columns):
            hit = [r for r in rows if match(r) and float(r["value"]) == float(v)]
            if not hit:
                continue
            r = hit[0]
            ax.add_patch(_rectangle(j, i, COLOURS[r["verdict"]]))
            ax.text(j, i, _cell_text(r), ha="center", va="center", fontsize=7.5,
                    color="white" if r["verdict"] == UNBOUNDED else "black")
            drawn += 1
    ax.set_xticks(range(len(columns)))
    ax.set_xticklabels([f"{v:g}" for v in columns], fontsize=8)
    ax.set_yticks(range(len(row_labels)))
    ax.set_yticklabels([lab for lab, _ in row_labels], fontsize=8)
    ax.tick_params(length=0)
    for side in ax.spines.values():
        side.set_visible(False)
    ax.set_title(title, fontsize=9.5)
    return drawn


def _rectangle(j, i, colour):
    from matplotlib.patches import Rectangle
    return Rectangle((j - 0.47, i - 0.45), 0.94, 0.9, facecolor=colour, edgecolor="none")


def scan_figure(rows, cases=("hydrostatic", "dambreak", "taylor-green"),
                schemes=("isph", "delta-isph", "brookshaw-isph")):
    """Two maps of judged rows (:func:`judge`): the CFL scan (one line per case and scheme)
    and delta-isph's delta scan at CFL 0.3 and at CFL 2 (one line per case and CFL). The
    number in a cell is the run's error (``error_value``), 'x' an unbounded run, and a '*'
    marks a tank whose fluid moved (RMS speed at or above 1 % of sqrt(g H))."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    fig, (a, b) = plt.subplots(2, 1, figsize=(8.5, 6.6),
                               gridspec_kw={"height_ratios": [len(cases) * len(schemes),
                                                              2 * len(cases)]})
    cfl_rows = [(f"{c} · {s}", lambda r, c=c, s=s: (r["case"], r["scheme"],
                                                    r["parameter"]) == (c, s, "cfl"))
                for c in cases for s in schemes]
    cfls = sorted({float(r["value"]) for r in rows if r["parameter"] == "cfl"})
    status_map(a, rows, cfl_rows, cfls, "CFL number C_u (delta = alpha = 0.02 for delta-isph)")
    delta_rows = []
    for c in cases:
        for param, label in (("delta", "CFL 0.3"), ("delta_at_cfl2", "CFL 2")):
            delta_rows.append((f"{c} · {label}",
                               lambda r, c=c, p=param: (r["case"], r["scheme"],
                                                        r["parameter"]) == (c, "delta-isph", p)))
    deltas = sorted({float(r["value"]) for r in rows
                     if r["parameter"] in ("delta", "delta_at_cfl2")})
    status_map(b, rows, delta_rows, deltas, "delta-isph: delta of eq. (11) at two CFL numbers")
    fig.legend(handles=[Patch(color=COLOURS[v], label=v) for v in VERDICTS], loc="lower center",
               ncol=3, fontsize=8.5, frameon=False,
               title="number: error; x: unbounded; *: tank fluid moving (RMS speed >= 1 % "
                     "of sqrt(gH))", title_fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig
