"""Physics checks at small resolution: each compares with an exact answer and can fail."""
import numpy as np
import pytest

from isph_teach import run


def test_delta_removes_the_hydrostatic_checkerboard():
    res = {s: run("hydrostatic", s, resolution=16, t_end=1.5,
                  params={"packing": "square"}).summary() for s in ("isph", "delta-isph")}
    i, d = res["isph"], res["delta-isph"]
    assert d["pressure_noise"] < 0.5 * i["pressure_noise"]
    assert d["hydrostatic_error"] < 0.05
    assert d["ppe_iterations_mean"] < i["ppe_iterations_mean"]
    assert d["particles_below_floor"] == 0 and i["particles_below_floor"] == 0


def _rest_state_motion(packing, t_end, resolution=16):
    """(max speed over the run / sqrt(g H), largest fluid displacement / dx) of the tank."""
    r = run("hydrostatic", "delta-isph", resolution=resolution, t_end=t_end,
            params={"packing": packing})
    start = r.snapshots[0]
    f = r.state.is_fluid
    moved = np.hypot(r.state.x[f] - start["x"][f], r.state.y[f] - start["y"][f]).max() / r.model.dx
    s = r.summary()
    assert s["max_displacement_dx"] == pytest.approx(moved, rel=1e-12)   # the summary's own
    speed = np.asarray(r.diagnostics["max_speed"])
    assert s["max_speed_over_run"] == speed.max()
    return float(speed.max() / np.sqrt(9.81 * 1.0)), float(moved)


def test_the_tank_on_the_hexagonal_packing_stays_at_rest():
    # the default packing is a rest state over 20 s: below 1 % of sqrt(g H) at every step,
    # no particle 0.2 dx from its start (measured: 0.86 %, 0.151 dx)
    speed, moved = _rest_state_motion("hexagonal", 20.0)
    assert speed < 0.01 and moved < 0.2


def test_the_tank_on_the_square_lattice_does_not_stay_at_rest():
    # the scene's docstring says so: the square lattice sets off and rearranges (measured:
    # 3.0 % of sqrt(g H) at t = 2 s, 0.6 dx)
    speed, moved = _rest_state_motion("square", 2.0)
    assert speed > 0.02 and moved > 0.4


def test_elliptical_drop_semi_axis():
    s = run("elliptical-drop", "delta-isph", resolution=20, t_end=0.0076).summary()
    assert s["semi_axis_error"] < 0.02
    assert s["semi_axis_b_exact"] > 1.5  # the drop did stretch (exact b(0.0076) = 1.94)


def test_runs_are_deterministic():
    a = run("dambreak", "delta-isph", resolution=8, t_end=0.05)
    b = run("dambreak", "delta-isph", resolution=8, t_end=0.05)
    assert np.array_equal(a.state.x, b.state.x) and np.array_equal(a.state.p, b.state.p)


def test_taylor_green_decay():
    # the exact max|u| decays as exp(-8 pi^2 nu t); delta-isph with the scene's recommended
    # shifting. Broken shifting gives >= 0.058 (no velocity correction) or 0.49 (none); a
    # noisier solver start 0.027-0.033. The value depends on the solver's starting point and
    # tolerance (data/bench/README.md), so a legitimate move means updating that README and
    # this pin, not loosening the first two bounds.
    s = run("taylor-green", "delta-isph", resolution=50, t_end=1.0).summary()
    assert s["decay_error"] < 0.025
    assert s["amplitude_error"] < 0.019
    assert s["decay_error"] == pytest.approx(0.0210, abs=0.003)
