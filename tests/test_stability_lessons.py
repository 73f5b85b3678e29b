"""Bounded is not correct (isph_teach.studies.stability_lessons, used by
notebooks/07_stability_at_the_extremes.ipynb)."""
import math
import os

import matplotlib
import numpy as np
import pytest

from isph_teach.bench import stability
from isph_teach.bench.sweep import run_point
from isph_teach.studies import stability_lessons as sl

matplotlib.use("Agg")
CSV = os.path.join(os.path.dirname(__file__), "..", "data", "bench", "stability.csv")


def _row(**kw):
    base = dict(case="hydrostatic", scheme="delta-isph", parameter="cfl", value=0.3,
                bounded=True, reason="", error_value=0.02, energy_ratio=1e-6)
    base.update(kw)
    return base


def test_rms_speed_from_the_energy_ratio():
    # a uniform speed u in a fluid of area A: energy 1/2 rho A u^2 = ratio rho A U^2
    U, u = 3.0, 0.06
    assert sl.rms_speed_fraction(0.5 * u * u / (U * U)) == pytest.approx(u / U)
    assert math.isnan(sl.rms_speed_fraction(None))
    assert math.isnan(sl.rms_speed_fraction(float("nan")))


def test_judge_the_three_verdicts_and_why():
    assert sl.judge(_row())["verdict"] == sl.RIGHT
    wrong = sl.judge(_row(error_value=0.1))
    assert wrong["verdict"] == sl.WRONG and not wrong["correct"] and "error" in wrong["why"]
    moving = sl.judge(_row(energy_ratio=0.5 * 0.02 ** 2))      # RMS speed 2 % of U
    assert moving["verdict"] == sl.WRONG and moving["speed_failed"]
    assert "RMS speed" in moving["why"]
    gone = sl.judge(_row(bounded=False, reason="the fluid speed ran away",
                         error_value=math.nan, energy_ratio=math.nan))
    assert gone["verdict"] == sl.UNBOUNDED and gone["why"] == "the fluid speed ran away"
    # an unknown error is not called correct, and a case without a speed test ignores it
    assert sl.judge(_row(error_value=math.nan))["verdict"] == sl.WRONG
    assert sl.judge(_row(case="dambreak", error_value=0.1, energy_ratio=0.2))["correct"]
    assert not sl.judge(_row(case="dambreak", error_value=0.2))["correct"]
    # the wall impact's volume error is judged by its size: spread or shrunk by 3 % is wrong
    for v, ok in ((0.01, True), (-0.01, True), (0.03, False), (-0.03, False)):
        assert sl.judge(_row(case="wall-impact", error_value=v, energy_ratio=0.2))["correct"] \
            is ok


def test_the_committed_scan_holds_a_bounded_but_wrong_tank():
    rows = [sl.judge(r) for r in stability.read_csv(CSV)]

    def one(scheme, parameter, value, case="hydrostatic"):
        hit = [r for r in rows if (r["case"], r["scheme"], r["parameter"], r["value"])
               == (case, scheme, parameter, value)]
        assert len(hit) == 1
        return hit[0]

    assert one("delta-isph", "cfl", 0.3)["verdict"] == sl.RIGHT
    assert one("isph", "cfl", 2.0)["verdict"] == sl.WRONG
    assert one("brookshaw-isph", "cfl", 2.0)["verdict"] == sl.UNBOUNDED
    n = {(c, s): (runs, b, ok) for c, s, runs, b, ok in sl.counts(rows)}
    assert all(ok <= b <= runs for runs, b, ok in n.values())
    assert n[("hydrostatic", "brookshaw-isph")][2] == 0     # it always sloshes


def test_scan_figure_draws_one_cell_per_run():
    rows = [sl.judge(r) for r in stability.read_csv(CSV)]
    fig = sl.scan_figure(rows)
    a, b = fig.axes[:2]
    n_cfl = sum(r["parameter"] == "cfl" for r in rows)
    n_delta = sum(r["parameter"] in ("delta", "delta_at_cfl2") for r in rows)
    assert len(a.patches) == n_cfl and len(b.patches) == n_delta
    assert len(a.texts) == n_cfl
    assert sum(t.get_text() == "x" for t in a.texts) == sum(
        r["parameter"] == "cfl" and not r["bounded"] for r in rows)
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_a_live_tank_at_cfl_2_is_bounded_but_not_correct():
    """The live version of the lesson's claim: the gravity-limited step of CFL 2 keeps the
    tank bounded and makes it wrong; CFL 0.3 is bounded and correct."""
    pts = stability.points(cases=["hydrostatic"], schemes=("delta-isph",),
                           scans={"cfl": [0.3, 2.0]})
    rows = [sl.judge(stability.classify(run_point(p))) for p in pts]
    assert [r["verdict"] for r in rows] == [sl.RIGHT, sl.WRONG]
    assert rows[1]["error_value"] > 3 * rows[0]["error_value"]
    assert np.isfinite(rows[1]["rms_speed_fraction"])


def test_a_result_is_judged_as_the_scan_judges_its_row():
    from isph_teach import TimeStepRule, run
    from isph_teach.simulation.errors import SimulationError
    pt = stability.points(cases=["hydrostatic"], schemes=("isph",), scans={"cfl": [2.0]})[0]
    scan = sl.judge(stability.classify(run_point(pt)))
    r = run("hydrostatic", "isph", resolution=pt["resolution"], t_end=pt["t_end"],
            timestep=TimeStepRule(cfl=2.0))
    mine = sl.row_from_result(r)
    for key in ("bounded", "correct", "verdict"):
        assert mine[key] == scan[key]
    assert mine["error_value"] == pytest.approx(scan["error_value"], rel=1e-12)
    assert mine["energy_ratio"] == pytest.approx(scan["energy_ratio"], rel=1e-12)
    with pytest.raises(SimulationError) as info:
        run("hydrostatic", "brookshaw-isph", resolution=16, t_end=1.0,
            timestep=TimeStepRule(cfl=2.0))
    gone = sl.row_from_result(info.value.result, failure=info.value)
    assert gone["verdict"] == sl.UNBOUNDED and "left the domain" in gone["why"]


def test_rms_speed_series_matches_the_particles():
    from isph_teach import run
    r = run("hydrostatic", "delta-isph", resolution=8, t_end=0.2)
    t, u = sl.rms_speed_series(r)
    f = r.state.is_fluid
    direct = np.sqrt(np.mean(r.state.ux[f] ** 2 + r.state.uy[f] ** 2)) / math.sqrt(9.81 * 1.0)
    assert t[-1] == pytest.approx(0.2) and u[0] == 0.0
    assert u[-1] == pytest.approx(direct, rel=1e-9)
    assert sl.row_from_result(r)["rms_speed_fraction"] == pytest.approx(u.max(), rel=1e-9)
