"""The wall-impact study: its set-up, its probe metrics on records whose answers are known,
and a real run whose surge cannot reach the wall before the ideal dam-break front does."""
import math

import numpy as np
import pytest

from isph_teach.bench.impact import impact_point, jet_and_lid, points
from isph_teach.scenes.wall_impact import (PROBE_HEIGHT, TANK_LENGTH, impact_metrics,
                                            moving_average, wall_impact_scene)


def test_scene_is_the_set_up_it_states():
    sc = wall_impact_scene(np.int64(10), height=0.3)
    assert sc.column_height == pytest.approx(0.3) and sc.column_width == pytest.approx(0.6)
    assert sc.length == pytest.approx(TANK_LENGTH * 0.3)
    assert sc.dx == pytest.approx(0.03)                    # H/dx = 10
    (name, x, y), low = sc.probe_locations()[0][:2]
    assert (x, y) == pytest.approx((sc.length, PROBE_HEIGHT * 0.3))
    assert low[1:] == pytest.approx((sc.length, 0.05 * 0.3))
    assert sc.wall_height >= 3.5 * 0.3 and sc.lid          # above the run-up jet


@pytest.mark.parametrize("kwargs, words", [
    (dict(h_over_dx=2), "h_over_dx"),
    (dict(h_over_dx="16"), "h_over_dx"),
    (dict(h_over_dx=True), "h_over_dx"),
    (dict(h_over_dx=16, height=0.0), "height"),
    (dict(h_over_dx=16, tank_length=2.0), "tank_length"),
])
def test_scene_refuses_what_it_cannot_build(kwargs, words):
    with pytest.raises(ValueError, match=words):
        wall_impact_scene(**kwargs)


def test_moving_average_of_a_line_is_the_line_and_of_a_step_a_ramp():
    T = np.linspace(0.0, 2.0, 301) ** 1.5 / 2 ** 0.5        # irregular samples on [0, 2]
    grid, s = moving_average(T, 3.0 * T + 1.0, width=0.1)
    inner = (grid > 0.06) & (grid < 1.94)
    assert np.allclose(s[inner], 3.0 * grid[inner] + 1.0, atol=1e-3)
    grid, s = moving_average(T, (T >= 1.0).astype(float), width=0.1)
    assert s[np.searchsorted(grid, 0.9)] == 0.0
    assert s[np.searchsorted(grid, 1.1)] == pytest.approx(1.0, abs=1e-12)
    assert s[np.searchsorted(grid, 1.0)] == pytest.approx(0.5, abs=0.05)   # mid-ramp
    with pytest.raises(ValueError, match="must not decrease"):
        moving_average([0.0, 2.0, 1.0], [0.0, 0.0, 0.0])


def test_metrics_of_a_known_record():
    # dry until T = 2.5, a dip to -0.4 for 0.1 of T, a peak of 1.5 at 2.9, then 0.6
    T = np.arange(0.0, 6.0, 0.002)
    P = np.where(T < 2.5, 0.0, 0.6 + 0.9 * np.exp(-((T - 2.9) / 0.08) ** 2))
    P = np.where((T >= 2.5) & (T < 2.6), -0.4, P)
    m = impact_metrics(T, P)
    assert m["arrival_T"] == pytest.approx(2.5, abs=0.003)
    assert m["suction"] == pytest.approx(-0.4, abs=0.03)    # the dip is as wide as the window
    assert 2.53 < m["suction_T"] < 2.57
    # the peak loses a little to the 0.1 T average: 0.9 * sqrt(pi) * 0.08 / 0.1 * erf(...)
    assert 1.3 < m["first_peak"] < 1.5 and m["first_peak_T"] == pytest.approx(2.9, abs=0.01)
    assert m["plateau"] == pytest.approx(0.6, abs=1e-6)
    assert m["peak_over_plateau"] == pytest.approx(m["first_peak"] / 0.6)


def test_metrics_of_a_dry_probe_and_of_a_short_record():
    T = np.linspace(0.0, 6.0, 100)
    assert all(math.isnan(v) for v in impact_metrics(T, 0 * T).values())
    m = impact_metrics(T[:50], np.where(T[:50] > 2.0, 0.5, 0.0))   # ends at T = 3
    assert m["first_peak"] == pytest.approx(0.5) and math.isnan(m["plateau"])


def test_a_real_run_reaches_the_wall_after_the_ideal_front_would():
    # Ritter's ideal front runs at 2 sqrt(gH): it covers the 3.366 H to the wall in T = 1.683
    row = impact_point(points(quick=True)[0])
    assert row["status"] == "completed", row.get("error")
    assert (TANK_LENGTH - 2.0) / 2.0 < row["arrival_T"] < 3.0
    assert 0.1 < row["first_peak"] < 5.0      # of the order of rho g H, and positive
    assert 0.1 < row["low_first_peak"] < 5.0
    assert 0.1 < row["panel_first_peak"] < 5.0
    assert len(row["panel_series"][1]) == len(row["series"][1])
    assert len(row["series"][0]) == len(row["series"][1]) > 100
    assert 0.5 < row["jet_top_H"] < 4.0      # started at 1 H; below the lid
    assert row["lid_particles"] == 0 and math.isnan(row["lid_T"])   # T = 3: no jet yet


def test_jet_and_lid_counts_the_particles_at_the_lid():
    sc = wall_impact_scene(10, height=0.3)    # dx 0.03 m, lid at 1.2 m
    s = math.sqrt(9.81 / 0.3)

    def snap(t, ys):
        ys = np.asarray(ys, float)
        return dict(t=t / s, y=np.r_[ys, 2.0], kind=np.r_[np.zeros(len(ys), np.int8), 1])
    snaps = [snap(1.0, [0.1, 0.5]), snap(4.0, [0.1, 1.19, 1.15]), snap(5.0, [1.19, 1.17, 1.0])]
    out = jet_and_lid(snaps, sc)              # the wall particle at 2 m is not fluid
    assert out["jet_top_H"] == pytest.approx(1.19 / 0.3)
    assert out["lid_particles"] == 2 and out["lid_T"] == pytest.approx(4.0)


def test_a_broken_point_is_a_row_that_says_so():
    row = impact_point(dict(config="three options", h_over_dx=1, t_end_T=1.0))
    assert row["status"] == "error" and "h_over_dx" in row["error"]


def test_the_one_option_off_runs_switch_off_each_option_once():
    # every configuration names all three options: one left out would follow the scene's
    # recommendation (the dam break recommends all three for delta-isph)
    from isph_teach.bench.impact import CONFIGS, MAIN, ONE_OFF, OPTIONS
    from isph_teach.scenes.wall_impact import wall_impact_scene
    assert [p["config"] for p in points()] == [c for c in MAIN for _ in range(3)]
    off = points(one_off=True)
    assert {p["h_over_dx"] for p in off} == {40, 80} and len(off) == 2 * len(OPTIONS)
    assert all(set(CONFIGS[c]) == set(OPTIONS) for c in CONFIGS)
    assert wall_impact_scene(8).recommended_treatment("delta-isph") == OPTIONS
    switched_off = [[k for k in OPTIONS if CONFIGS[c][k] == 0.0] for c in ONE_OFF]
    assert sorted(switched_off) == sorted([k] for k in OPTIONS)   # each one, once
    for c in ONE_OFF:
        assert all(CONFIGS[c][k] in (0.0, OPTIONS[k]) for k in OPTIONS)
    assert {p["h_over_dx"] for p in points(quick=True, one_off=True)} == {8}


def test_the_realisations_reach_the_run():
    # the same configuration under another CFL number or PPE tolerance is another run
    from isph_teach.bench.impact import MAIN, REALISATIONS
    real = points(realisations=True)
    assert len(real) == len(MAIN) * 2 * len(REALISATIONS)
    assert {p["h_over_dx"] for p in real} == {40, 80}
    rows = {v: impact_point(dict(config="three options", variant=v, h_over_dx=8,
                                 t_end_T=0.5))
            for v in ("default", "cfl 0.32", "rtol 1e-10")}
    assert all(r["status"] == "completed" for r in rows.values()), rows
    assert rows["cfl 0.32"]["steps"] < rows["default"]["steps"]
    v = {k: r["volume_change"] for k, r in rows.items()}
    assert v["rtol 1e-10"] != v["default"] and abs(v["rtol 1e-10"] - v["default"]) < 1e-3


def test_one_option_off_and_realisations_are_refused_together(tmp_path, capsys):
    from isph_teach.bench.__main__ import main
    assert main(["impact", "--one-option-off", "--realisations", "--quick", "--out",
                 str(tmp_path)]) == 2
    assert "--realisations" in capsys.readouterr().err


def test_the_panel_is_points_at_most_dx_apart_from_0_1_to_0_3_H():
    from isph_teach.scenes.wall_impact import PANEL, panel_heights
    for n in (4, 7.5, 16, 40, 80):
        y = panel_heights(n)
        assert y[0] == PANEL[0] and y[-1] == pytest.approx(PANEL[1])
        assert np.all(np.diff(y) <= 1.0 / n + 1e-12) and len(y) == math.ceil(0.2 * n - 1e-9) + 1
    assert len(panel_heights(40)) == 9                      # 0.025 H = dx apart
    sc = wall_impact_scene(40)
    panel = [p for p in sc.probes if p[0].startswith("panel_")]
    assert [p[0] for p in panel] == [f"panel_{k:02d}" for k in range(9)]
    assert all(p[1] == pytest.approx(TANK_LENGTH * 0.3) for p in panel)
    assert [p[2] for p in panel] == pytest.approx(0.3 * panel_heights(40))


def test_the_panel_record_is_the_mean_of_its_points():
    from types import SimpleNamespace
    from isph_teach.scenes.wall_impact import probe_record, time_scale
    sc = wall_impact_scene(8)
    rgh = sc.rho * sc.g * sc.column_height
    probes = {"t": [0.0, 0.1], "wall": [9.0, 9.0], "panel_00": [0.0, rgh],
              "panel_01": [rgh, 2 * rgh],
              "panel_02": [2 * rgh, 0.0]}
    T, P = probe_record(SimpleNamespace(probes=probes), sc, "panel")
    assert np.allclose(T, [0.0, 0.1 * time_scale(sc)]) and np.allclose(P, [1.0, 1.0])
    with pytest.raises(ValueError, match="no panel probes"):
        probe_record(SimpleNamespace(probes={"t": [0.0], "wall": [1.0]}), sc, "panel")
