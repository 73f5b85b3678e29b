"""The helpers of notebooks/10_walls_and_pairs (isph_teach.studies.wall_lessons)."""
import json
import math
import os

import matplotlib
import numpy as np
import pytest

from isph_teach import run
from isph_teach.studies import wall_lessons as wl

matplotlib.use("Agg")
DATA = os.path.join(os.path.dirname(__file__), "..", "data")


def test_the_lesson_runs_the_options_of_the_wall_impact_suite():
    from isph_teach.bench import impact
    assert wl.OPTIONS == impact.OPTIONS == impact.CONFIGS["three options"]


def test_kernel_push_is_largest_at_half_h_and_linear_at_zero():
    r = np.linspace(0.0, 2.6, 2601)
    push = wl.kernel_push(r)
    assert push[0] == 0.0 and push[-1] == 0.0
    assert r[np.argmax(push)] == pytest.approx(0.65, abs=1e-3)     # q = 1/2, h = 1.3 dx
    assert push.max() == pytest.approx(1.0, abs=1e-6)
    # W'(r) = -(35 / 4 pi h^3) q (1 - q/2)^3: the share is that over its value at q = 1/2
    q = 0.3 / 1.3
    assert wl.kernel_push(0.3) == pytest.approx(q * (1 - q / 2) ** 3 / (0.5 * 0.75 ** 3))
    assert isinstance(wl.kernel_push(0.3), float)
    with pytest.raises(ValueError, match="distances >= 0"):
        wl.kernel_push(-0.1)
    with pytest.raises(ValueError, match="distances >= 0"):
        wl.kernel_push([0.1, float("nan")])


def test_outcome_reads_a_completed_and_a_failed_summary():
    done = wl.outcome({"status": "completed", "t_end": 6.0, "wall_corrections": 3,
                       "wall_contacts": 4, "particles_separated": 5,
                       "min_fluid_distance_dx": 0.2, "volume_change": 0.01,
                       "P3": {"noise_index": 350.0}})
    assert done == dict(status="completed", t_reached=6.0, wall_corrections=3, wall_contacts=4,
                        particles_separated=5, min_fluid_distance_dx=0.2, volume_change=0.01,
                        P3_noise_index=350.0)
    failed = wl.outcome({"status": "failed", "t_end": 1.3, "last_good_t": 1.3,
                         "failure_t": 1.31, "min_fluid_distance_dx": None})
    assert failed["t_reached"] == 1.3 and failed["wall_corrections"] == 0
    assert math.isnan(failed["min_fluid_distance_dx"]) and math.isnan(failed["P3_noise_index"])
    lines = wl.outcome_table({"a run": done, "a failed run": failed})
    assert len(lines) == 3 and "P3 noise index" in lines[0]
    assert lines[1].split()[-2:] == ["350", "Pa"] and lines[2].split()[-1] == "-"
    assert len({len(line) for line in lines}) == 1                 # aligned columns


def test_committed_outcomes_are_the_committed_summaries():
    rows = wl.committed_outcomes(os.path.join(DATA, "spheric2"))
    assert list(rows) == [label for label, _ in wl.COMMITTED_64]
    for label, folder in wl.COMMITTED_64:
        with open(os.path.join(DATA, "spheric2", folder, "summary.json")) as fh:
            s = json.load(fh)
        assert rows[label]["P3_noise_index"] == s["P3"]["noise_index"]
        assert rows[label]["wall_corrections"] == s["wall_corrections"]
        assert rows[label]["volume_change"] == s["volume_change"]


def test_impact_records_select_one_resolution(tmp_path):
    path = tmp_path / "series.csv"
    path.write_text("# a comment line\n"
                    "config,h_over_dx,T,P_smoothed,low_P_smoothed,panel_P_smoothed\n"
                    "paper,16,2.0,0.0,0.1,0.3\npaper,16,2.1,0.5,0.2,0.4\npaper,40,2.0,9,9,9\n"
                    "three options,16,2.0,-0.1,0.3,0.0\n")
    rec = wl.impact_records(path, 16)
    assert list(rec) == ["paper", "three options"]
    T, P, low, panel = rec["paper"]
    assert np.array_equal(T, [2.0, 2.1]) and np.array_equal(P, [0.0, 0.5])
    assert np.array_equal(low, [0.1, 0.2]) and np.array_equal(panel, [0.3, 0.4])
    with pytest.raises(ValueError, match="no series at h_over_dx = 80"):
        wl.impact_records(path, 80)
    committed = wl.impact_records(os.path.join(DATA, "wall_impact", "impact_series.csv"), 80)
    assert set(committed) == {"paper", "three options"}
    fig = wl.impact_figure(committed)
    assert len(fig.axes) == 3


def test_paired_marks_both_particles_of_a_close_pair_and_nothing_else():
    r = run("hydrostatic", "delta-isph", resolution=8, t_end=0.01)
    s, dx = r.state, r.scene.dx
    assert not wl.paired(s, dx).any()
    f = np.nonzero(s.is_fluid)[0]
    a, b = f[10], f[11]
    s.x[b], s.y[b] = s.x[a] + 0.05 * dx, s.y[a]
    mask = wl.paired(s, dx)
    assert sorted(f[mask]) == sorted([a, b])
    assert not wl.paired(s, dx, below=0.04).any()
    w = np.nonzero(~s.is_fluid)[0][0]                      # a fluid particle on a wall particle
    s.x[b], s.y[b] = s.x[w], s.y[w]
    assert not wl.paired(s, dx).any()                      # fluid-fluid pairs only
    with pytest.raises(ValueError, match="distance > 0"):
        wl.paired(s, dx, below=0)


def test_impact_suctions_merge_the_suites_and_refuse_a_twice_found_configuration(tmp_path):
    head = ("# comment\nconfig,h_over_dx,status,suction,low_suction,panel_suction\n")
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text(head + "paper,80,completed,-0.005,0,-0.001\n"
                 "three options,80,completed,-0.08,-0.02,-0.03\n"
                 "paper,40,completed,-0.5,-0.5,-0.5\n")
    b.write_text(head + "no wall contact,80,failed,-0.004,-0.14,0.0\n")
    out = wl.impact_suctions([a, b], 80)
    assert out == {"paper": dict(wall=-0.005, low=0.0, panel=-0.001, status="completed"),
                   "three options": dict(wall=-0.08, low=-0.02, panel=-0.03, status="completed"),
                   "no wall contact": dict(wall=-0.004, low=-0.14, panel=0.0, status="failed")}
    with pytest.raises(ValueError, match="found twice"):
        wl.impact_suctions([a, a], 80)
    with pytest.raises(ValueError, match="no rows at h_over_dx = 16"):
        wl.impact_suctions([a, b], 16)
    committed = wl.impact_suctions([os.path.join(DATA, "wall_impact", "impact.csv")], 80)
    assert set(committed) == {"paper", "three options"}


def test_impact_realisations_key_each_run_by_configuration_and_variant(tmp_path):
    head = "config,variant,h_over_dx,status,suction,low_suction,panel_suction\n"
    a = tmp_path / "a.csv"
    a.write_text(head + "paper,default,80,completed,-0.005,0,-0.001\n"
                 "paper,cfl 0.28,80,completed,-0.03,-0.2,-0.02\n"
                 "paper,default,40,completed,-0.5,-0.5,-0.5\n")
    out = wl.impact_realisations(a, 80)
    assert out == {"paper": {"default": dict(wall=-0.005, low=0.0, panel=-0.001,
                                             status="completed"),
                             "cfl 0.28": dict(wall=-0.03, low=-0.2, panel=-0.02,
                                              status="completed")}}
    a.write_text(head + "paper,default,80,completed,0,0,0\npaper,default,80,completed,0,0,0\n")
    with pytest.raises(ValueError, match="found twice"):
        wl.impact_realisations(a, 80)
    committed = wl.impact_realisations(
        os.path.join(DATA, "wall_impact", "realisations", "impact.csv"), 80)
    assert {c: len(v) for c, v in committed.items()} == {"paper": 5, "three options": 5}
    # the committed suite's runs are its default realisations
    main = wl.impact_suctions([os.path.join(DATA, "wall_impact", "impact.csv")], 80)
    for c in main:
        assert {k: main[c][k] for k in ("wall", "low", "panel")} == \
            {k: committed[c]["default"][k] for k in ("wall", "low", "panel")}


def test_impact_zone_counts_what_the_probe_averages():
    from isph_teach.scenes.wall_impact import wall_impact_scene
    sc = wall_impact_scene(40)                     # dx 7.5 mm: the two probes 6 dx apart
    _, s = sc.build(wall_layers=3)
    dry = wl.impact_zone(s, sc)                    # at T ~ 0 the far wall is dry
    assert dry["n_probe"] == 0 == dry["n_zone"] and math.isnan(dry["zone_std"])
    _, px, py = sc.probes[0]
    f = np.nonzero(s.is_fluid)[0][:3]             # three particles put at the probe
    s.x[f] = px - np.array([0.5, 1.0, 1.5]) * sc.dx
    s.y[f] = py
    rgh = sc.rho * sc.g * sc.column_height
    s.p[f] = np.array([-1.0, 0.0, 2.0]) * rgh
    z = wl.impact_zone(s, sc)
    assert z["n_probe"] == 3 and (z["probe_min"], z["probe_max"]) == pytest.approx((-1.0, 2.0))
    assert z["n_zone"] == 3 and z["zone_std"] == pytest.approx(np.std([-1.0, 0.0, 2.0]))
    assert wl.impact_zone(s, sc, depth=1.2)["n_zone"] == 2
    assert wl.impact_zone(s, sc, probe="low")["n_probe"] == 0      # 0.15 H = 6 dx lower
    with pytest.raises(ValueError, match="probe must be one of"):
        wl.impact_zone(s, sc, probe="P3")
