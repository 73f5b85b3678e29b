"""SPHERIC Test 2 section: geometry, probes on walls, metrics, reference-missing path, CLI."""
import csv
import json
import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import cKDTree

from isph_teach import SolverSettings, make_scene, run, solve_linear
from isph_teach.scenes.spheric2 import metrics as sm
from isph_teach.cli import main
from isph_teach.simulation.probes import ProbeSet
from isph_teach.sph.state import make_state


@pytest.mark.parametrize("res", [8, 20, 32])
def test_geometry_box_solid_no_overlap_probes_on_faces(res):
    sc = make_scene("spheric2", res)
    model, st = sc.build(6)
    geo, dx = sc.geometry(), sc.dx
    f = st.is_fluid
    # no two particles closer than dx (no overlap of box, floor, end walls, fluid)
    d, _ = cKDTree(np.c_[st.x, st.y]).query(np.c_[st.x, st.y], k=2)
    assert d[:, 1].min() >= dx * (1 - 1e-9)
    # no fluid inside the box or the walls
    inside = (st.x > geo["box_x0"]) & (st.x < geo["box_x1"]) & (st.y < geo["box_top"])
    assert not np.any(inside & f)
    assert np.all(st.y[f] > 0) and np.all(st.x[f] > geo["tank_x0"])
    assert np.all(st.x[f] < geo["tank_x1"])
    # the box is solid: every lattice cell of it holds a wall particle
    box = inside & ~f & (st.y > 0)
    nx = int(round((geo["box_x1"] - geo["box_x0"]) / dx))
    assert len(np.unique(np.round(st.x[box] / dx, 6))) == nx
    ny = int(np.floor(0.161 / dx))
    assert box.sum() == nx * ny
    # faces exact where the probes sit; no tunnel between the box and the floor
    dy = 0.161 / ny
    assert st.x[box].max() == pytest.approx(0.8245 - 0.5 * dx)
    assert st.y[box].max() == pytest.approx(0.161 - 0.5 * dy)
    assert st.y[box].min() == pytest.approx(0.5 * dy) and dx <= dy < 1.5 * dx
    assert abs(geo["box_x0"] - 0.6635) <= 0.5 * dx + 1e-12
    assert abs(geo["tank_x1"] - 3.22) <= 0.5 * dx + 1e-12
    # water column: 0.55 m deep, from about x = 1.992 to the right wall
    assert st.y[f].max() == pytest.approx(geo["column_height"] - 0.5 * dx)
    assert st.x[f].min() == pytest.approx(geo["column_x0"] + 0.5 * dx)
    assert abs(geo["column_x0"] - 1.992) <= 0.5 * dx + 1e-12
    pp, gg = sc.probe_locations()
    assert [p[0] for p in pp] == [f"P{i}" for i in range(1, 9)]
    assert [p[1:] for p in pp[:4]] == [(0.8245, z) for z in (0.021, 0.061, 0.101, 0.141)]
    assert [p[1:] for p in pp[4:]] == [(x, 0.161) for x in (0.8035, 0.7635, 0.7235, 0.6835)]
    assert gg == [("H1", 0.496), ("H2", 0.992), ("H3", 1.488), ("H4", 2.638)]


def test_probe_on_box_reads_fluid_only_hydrostatic():
    """Still water 0.4 m deep in front of and over the box; walls carry a bogus pressure."""
    sc = make_scene("spheric2", 32)
    model, st0 = sc.build(6)
    dx, rho, g, depth = sc.dx, sc.rho, sc.g, 0.4
    geo = sc.geometry()
    xs = np.arange(geo["box_x0"] + 0.5 * dx, 1.6, dx)
    ys = np.arange(0.5 * dx, depth, dx)
    X, Y = [a.ravel() for a in np.meshgrid(xs, ys, indexing="ij")]
    keep = ~((X < geo["box_x1"]) & (Y < geo["box_top"]))
    X, Y = X[keep], Y[keep]
    f = ~st0.is_fluid
    st = make_state((X, Y), (0 * X, 0 * X), rho * g * (depth - Y),
                    (st0.x[f], st0.y[f]), np.full(f.sum(), 1e6), dx)
    out = ProbeSet(*sc.probe_locations()).sample(st, model)
    for name, px, pz in sc.probe_locations()[0]:
        exact = rho * g * (depth - pz)
        assert abs(out[name] - exact) < 1.5 * rho * g * dx, (name, out[name], exact)
    # dry probe reads 0
    st.y[st.is_fluid] += 10.0
    assert ProbeSet(*sc.probe_locations()).sample(st, model)["P1"] == 0.0


def test_gauges_read_depth_and_tell_a_droplet_pair_from_the_water():
    """Wetted length = depth of still water; a tight pair of particles 0.8 m up moves the
    highest-level reading to 0.8 m and the wetted length by one dx; an air gap is not water."""
    sc = make_scene("spheric2", 32)
    model, st0 = sc.build(6)
    dx = sc.dx
    w = ~st0.is_fluid

    def read(X, Y):
        st = make_state((X, Y), (0 * X, 0 * X), 0 * X, (st0.x[w], st0.y[w]),
                        np.zeros(w.sum()), dx)
        return ProbeSet(*sc.probe_locations()).sample(st, model)

    xs = np.arange(1.2 + 0.5 * dx, 1.8, dx)            # around H3 (x = 1.488)
    layer = lambda y0, y1: [a.ravel() for a in np.meshgrid(xs, np.arange(y0 + 0.5 * dx, y1, dx),
                                                           indexing="ij")]
    X, Y = layer(0.0, 0.3)
    depth = (len(Y) // len(xs)) * dx
    still = read(X, Y)
    assert still["H3"] == pytest.approx(depth, abs=0.25 * dx)
    assert depth - 0.25 * dx <= still["H3_top"] <= depth
    assert still["H2"] == still["H2_top"] == 0.0       # dry gauges
    spray = read(np.r_[X, 1.488, 1.488 + 0.3 * dx], np.r_[Y, 0.8, 0.8])
    assert spray["H3_top"] == pytest.approx(0.8, abs=dx)
    assert 0 < spray["H3"] - still["H3"] <= 1.25 * dx
    X2, Y2 = layer(0.5, 0.6)                           # a slab of water above an air gap
    gap = read(np.r_[X, X2], np.r_[Y, Y2])
    assert gap["H3"] == pytest.approx(depth + round(0.1 / dx) * dx, abs=0.5 * dx)
    assert gap["H3_top"] == pytest.approx(0.5 + round(0.1 / dx) * dx, abs=0.5 * dx)


def test_noise_index_of_sine_and_white_noise():
    t = np.arange(0.0, 6.0, 1e-3)
    sine = 1000.0 * np.sin(2 * np.pi * 1.0 * t)
    assert sm.noise_index(t, sine, 0.5, 5.0) < 1e-3 * 1000.0
    rng = np.random.default_rng(1)
    noisy = sine + rng.normal(0.0, 50.0, t.size)
    n = sm.noise_index(t, noisy, 0.5, 5.0)
    assert n == pytest.approx(50.0 * math.sqrt(20 / 21), rel=0.05)
    # uneven sampling (like a run's time steps) gives the same answer for a smooth signal
    tu = np.sort(rng.uniform(0, 6, 9000))
    assert sm.noise_index(tu, 1000 * np.sin(2 * np.pi * tu), 0.5, 5.0) < 1.0
    with pytest.raises(ValueError, match="too short"):
        sm.noise_index(t[:15], sine[:15], 0.0, 0.01)
    with pytest.raises(ValueError, match="same length|one length"):
        sm.noise_index(t, sine[:-1], 0.5, 5.0)


@pytest.mark.parametrize("shift", [0.05, -0.08, 0.0])
def test_lag_of_shifted_copy_is_recovered(shift):
    t = np.arange(0.0, 6.0, 1e-3)
    ref = 0.25 * np.clip(t - 0.37, 0, None) ** 0.5 * np.exp(-0.3 * t) + 0.05 * np.sin(3 * t)
    sim_t = np.arange(0.0, 6.0, 7.3e-4)
    sim = np.interp(sim_t - shift, t, ref)
    lag, corr = sm.time_lag(sim_t, sim, t, ref, 0.2, 4.5)
    assert lag == pytest.approx(shift, abs=1.5e-3) and corr > 0.999
    assert sm.rms_error(t, ref, t, ref, 0.2, 4.5) == pytest.approx(0.0, abs=1e-12)
    assert sm.rms_error(t, ref + 0.01, t, ref, 0.2, 4.5) == pytest.approx(0.01)


def _fake_probes(t_end=2.0):
    t = np.arange(0.0, t_end, 1e-3)
    pr = {"t": list(t)}
    for name in sm.PRESSURE:
        pr[name] = list(1000 * np.exp(-((t - 0.5) / 0.1) ** 2))
    for name in sm.HEIGHT:
        pr[name] = list(0.2 * np.clip(t - 0.3, 0, 1))
    return pr


def test_metrics_without_reference_skip_comparison(monkeypatch):
    def missing():
        raise FileNotFoundError("reference set 'spheric2-experiment' not found in [...]")
    monkeypatch.setattr(sm, "experiment", missing)
    out = sm.probe_metrics(_fake_probes())
    assert "not found" in out["reference"]
    assert out["P3"]["peak"] == pytest.approx(1000.0) and out["P3"]["peak_time"] == 0.5
    assert all("rms_error" not in out[k] and "experiment" not in out[k] for k in sm.PRESSURE)
    assert "metrics_note" in out and out["metric_windows"]["noise"] == [0.5, pytest.approx(1.999)]


def test_reference_lookup_raises_clear_error(monkeypatch, tmp_path):
    import isph_teach.scenes.reference as ref
    monkeypatch.setattr(ref, "_candidates", lambda d: iter([str(tmp_path)]))
    with pytest.raises(FileNotFoundError, match="spheric_test2.*not found"):
        sm.experiment()


def test_metrics_with_reference_windows_and_lag():
    from conftest import reference_or_skip
    reference_or_skip("spheric2-experiment")
    exp = sm.experiment()
    t = np.arange(0.0, 6.0, 1e-3)
    probes = {"t": t}
    for name in sm.PRESSURE + sm.HEIGHT:
        probes[name] = np.interp(t - 0.04, exp[0], exp[1][name])   # the experiment, 40 ms late
    probes["H2_top"] = probes["H2"] + 0.1                          # and a reading 0.1 m high
    out = sm.probe_metrics(probes)
    assert out["H2_top"]["rms_error"] == pytest.approx(0.1, abs=0.02)
    assert out["metric_windows"]["height_rms"] == [0.2, 4.5]
    assert out["H2"]["lag_xcorr"] == pytest.approx(0.04, abs=2e-3)
    assert out["H2"]["arrival_lag"] == pytest.approx(0.04, abs=3e-3)
    assert out["H2"]["rms_error"] < 0.02
    assert out["P1"]["peak_time_lag"] == pytest.approx(0.04, abs=2e-3)
    assert abs(out["P1"]["peak_relative_to_experiment"]) < 0.05
    assert "experiment" not in out["P1"]     # no reference numbers in a result
    assert "metrics_note" not in out


def test_solver_falls_back_to_gmres_when_bicgstab_fails():
    n = 60
    A = sp.diags([-1.0, 2.2, -1.0], [-1, 0, 1], shape=(n, n)).tocsr()
    b = np.ones(n)
    x, info = solve_linear(A, b, settings=SolverSettings(method="bicgstab", maxiter=1))
    assert info.method == "bicgstab+gmres" and info.converged and info.iterations > 1
    assert np.linalg.norm(A @ x - b) < 1e-6 * np.linalg.norm(b)
    _, info = solve_linear(A, b, settings=SolverSettings(method="bicgstab", maxiter=1,
                                                         fallback="none"))
    assert info.method == "bicgstab" and not info.converged


def test_cli_run_writes_probes_summary_and_figures(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "spheric2", "--scheme", "delta-isph", "--resolution", "8",
                 "--t-end", "0.05", "--out", str(out), "--quiet"]) == 0
    with open(out / "probes.csv") as fh:
        header = next(csv.reader(fh))
    assert header == (["t"] + [f"P{i}" for i in range(1, 9)] + [f"H{i}" for i in range(1, 5)]
                      + [f"H{i}_top" for i in range(1, 5)])
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and "P3" in s and "noise_index" not in s["P3"]
    assert s["metric_windows"]["noise"] is None      # t_end before the window: skipped
    assert (out / "figure_probes_P1-P8.png").stat().st_size > 1000
    assert (out / "figure_pressure_fields.png").exists()


def test_cli_compare_and_ppe_study(tmp_path, capsys):
    assert main(["compare", "spheric2", "--schemes", "isph,wcsph", "--resolution", "8",
                 "--t-end", "0.05", "--out", str(tmp_path)]) == 2
    assert "unknown scheme" in capsys.readouterr().err
    assert main(["compare", "spheric2", "--resolution", "8", "--t-end", "0.05",
                 "--field-times", "1.0", "--out", str(tmp_path)]) == 2
    assert main(["compare", "spheric2", "--schemes", "isph,delta-isph", "--resolution", "8",
                 "--t-end", "0.04", "--field-times", "0.02,0.04", "--out", str(tmp_path),
                 "--quiet", "--ppe-study"]) == 0
    for name in ("spheric2_pressure_fields.png", "spheric2_P3.png", "spheric2_H2.png",
                 "spheric2_P3.csv", "spheric2_ppe_iterations.csv", "ppe_study.json"):
        assert (tmp_path / name).stat().st_size > 100, name
    study = json.loads((tmp_path / "ppe_study.json").read_text())
    entry = study["summary"]["bicgstab/jacobi/zero"]
    assert entry["brookshaw_unconverged"] == 0 and entry["dg+delta_iterations_mean"] > 0
    # --reuse redraws from the saved runs without running
    assert main(["compare", "spheric2", "--schemes", "isph", "--resolution", "8",
                 "--t-end", "0.04", "--field-times", "0.04", "--out", str(tmp_path),
                 "--quiet", "--reuse"]) == 0
    assert main(["compare", "spheric2", "--schemes", "brookshaw-isph", "--resolution", "8",
                 "--t-end", "0.04", "--out", str(tmp_path), "--quiet", "--reuse"]) == 2


def test_after_step_mirrors_penetrating_particles_out_of_the_solid():
    sc = make_scene("spheric2", 16, wall_safeguard="on")
    model, st = sc.build(3)
    g = sc.geometry()
    f = np.nonzero(st.is_fluid)[0][:4]
    st.x[f] = [1.0, g["box_x1"] - 0.2 * sc.dx, 0.74, g["tank_x0"] - 0.01]
    st.y[f] = [-0.01, 0.05, g["box_top"] - 0.1 * sc.dx, 0.3]
    st.ux[f] = [1.0, -2.0, 0.5, -1.0]
    st.uy[f] = [-3.0, 0.0, -1.0, 0.2]
    before = st.x.copy(), st.y.copy()
    assert sc.after_step(st) == 4
    assert st.y[f[0]] == pytest.approx(0.01) and st.uy[f[0]] == 0.0 and st.ux[f[0]] == 1.0
    assert st.x[f[1]] == pytest.approx(g["box_x1"] + 0.2 * sc.dx) and st.ux[f[1]] == 0.0
    assert st.y[f[2]] == pytest.approx(g["box_top"] + 0.1 * sc.dx) and st.uy[f[2]] == 0.0
    assert st.ux[f[2]] == 0.5
    assert st.x[f[3]] == pytest.approx(g["tank_x0"] + 0.01) and st.ux[f[3]] == 0.0
    others = np.setdiff1d(np.nonzero(st.is_fluid)[0], f)
    assert np.array_equal(st.x[others], before[0][others])
    assert sc.after_step(st) == 0    # the run sums the counts (result.scene_corrections)


def test_the_wall_safeguard_is_a_switch_and_off_by_default():
    sc = make_scene("spheric2", 16)
    assert sc.wall_safeguard is False
    model, st = sc.build(3)
    f = np.nonzero(st.is_fluid)[0][0]
    st.y[f] = -0.01
    assert sc.after_step(st) == 0 and st.y[f] == -0.01
    assert make_scene("spheric2", 16, wall_safeguard="on").after_step(st) == 1


def test_the_scene_recommends_the_options_that_hold_it_and_the_user_overrides_them(tmp_path):
    """spheric2's default: wall contact 0.75 dx and pair separation 0.5 dx for every scheme,
    the volume correction (beta 0.02) for delta-isph and brookshaw-isph; an option the user
    sets wins; PAPER_ONLY is the paper's scheme; the hydrostatic tank recommends nothing, the
    dam break the three options for delta-isph only. The CLI's default reaches
    parameters.json."""
    from isph_teach import PAPER_ONLY, make_scheme
    sc = make_scene("spheric2", 16)
    opts = lambda s: (s.wall_contact, s.pair_separation, s.volume_correction)
    assert opts(make_scheme("delta-isph").resolved(sc)) == (0.75, 0.5, 0.02)
    assert opts(make_scheme("isph").resolved(sc)) == (0.75, 0.5, 0.0)
    assert opts(make_scheme("brookshaw-isph").resolved(sc)) == (0.75, 0.5, 0.02)
    assert opts(make_scheme("delta-isph", pair_separation=0.0).resolved(sc)) == (0.75, 0.0, 0.02)
    assert opts(make_scheme("delta-isph", **PAPER_ONLY).resolved(sc)) == (0.0, 0.0, 0.0)
    assert opts(make_scheme("delta-isph").resolved(make_scene("hydrostatic", 16))) \
        == (0.0, 0.0, 0.0)
    # the dam break: all three for delta-isph, nothing for the others
    db = make_scene("dambreak", 16)
    assert opts(make_scheme("delta-isph").resolved(db)) == (0.75, 0.5, 0.02)
    assert opts(make_scheme("brookshaw-isph").resolved(db)) == (0.0, 0.0, 0.0)
    assert opts(make_scheme("delta-isph").resolved()) == (0.0, 0.0, 0.0)
    assert main(["run", "spheric2", "--resolution", "8", "--t-end", "0.01", "--quiet",
                 "--pair-separation", "0", "--out", str(tmp_path / "r")]) == 0
    scheme = json.loads((tmp_path / "r" / "parameters.json").read_text())["scheme"]
    assert [scheme[k] for k in ("wall_contact", "pair_separation", "volume_correction")] \
        == [0.75, 0.0, 0.02]


def test_compare_keeps_a_failed_run(tmp_path, monkeypatch):
    import isph_teach.simulation.loop as simmod
    from isph_teach.studies.compare import run_one
    from isph_teach.simulation.errors import SimulationError
    real, calls = simmod.advance, {"n": 0}

    def failing(*a, **k):
        calls["n"] += 1
        if calls["n"] == 4:
            raise SimulationError("boom", 4, 0.0)
        return real(*a, **k)
    monkeypatch.setattr(simmod, "advance", failing)
    with pytest.warns(RuntimeWarning, match="isph failed: boom"):
        r = run_one("spheric2", "isph", 8, 0.05, str(tmp_path))
    assert r.failure and len(r.history) == 3
    s = json.loads((tmp_path / "isph" / "summary.json").read_text())
    assert s["status"] == "failed" and (tmp_path / "isph" / "result.pkl").exists()


def test_the_ppe_study_summary_gives_medians_beside_means():
    """One unconverged solve counts at its cap (5000) and dominates the mean; the median and
    the unconverged count say so (isph_teach.studies.pressure_iterations.summarise)."""
    from isph_teach.studies.pressure_iterations import summarise
    rows = [dict(config_from="delta-isph", t=t, system=name, method="bicgstab",
                 preconditioner="jacobi", guess="zero", iterations=its, converged=its < 5000)
            for name, counts in (("dg", (100, 5000, 120)), ("dg+delta", (30, 40, 30)),
                                 ("brookshaw", (50, 60, 60)))
            for t, its in zip((1.0, 2.0, 3.0), counts)]
    e = summarise(rows)["bicgstab/jacobi/zero"]
    assert e["dg_iterations_mean"] == pytest.approx(1740.0) and e["dg_iterations_median"] == 120
    assert e["dg_unconverged"] == 1 and e["brookshaw_unconverged"] == 0
    assert e["dg_over_brookshaw_median_ratio"] == pytest.approx(2.0)
    assert e["dg+delta_over_brookshaw_median_ratio"] == pytest.approx(0.6)
