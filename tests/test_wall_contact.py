"""Walls push and never pull: the velocity update's wall pairs (operators.gradient_plus_walls_push)."""
import numpy as np

from isph_teach import run
from isph_teach import operators as op
from isph_teach.neighbours import find_pairs


def _row_of_wall_and_one_fluid_particle(p_fluid, p_wall):
    dx = 0.1
    xw = np.arange(-3, 4) * dx
    x = np.r_[xw, xw, 0.0]
    y = np.r_[np.zeros(7), -dx * np.ones(7), 0.8 * dx]   # two wall layers, fluid above
    is_fluid = np.r_[np.zeros(14, bool), True]
    p = np.r_[np.full(14, p_wall), p_fluid]
    vol = np.full(len(x), dx * dx)
    return find_pairs(x, y, 1.3 * dx), vol, p, is_fluid


def test_equals_plain_g_plus_when_no_wall_pair_is_in_tension():
    pairs, vol, p, f = _row_of_wall_and_one_fluid_particle(300.0, 100.0)
    a = op.gradient_plus_walls_push(pairs, vol, p, f)
    b = op.gradient_plus(pairs, vol, p)
    assert np.allclose(a, b, rtol=0, atol=0)
    # pressure pushes the fluid particle away from the wall (up): -G+p / rho > 0 in y
    assert -a[1][-1] > 0


def test_a_wall_never_pulls_a_fluid_particle_in():
    pairs, vol, p, f = _row_of_wall_and_one_fluid_particle(-2000.0, -800.0)
    gx, gy = op.gradient_plus_walls_push(pairs, vol, p, f)
    plain = op.gradient_plus(pairs, vol, p)
    assert plain[1][-1] > 0            # plain G+: suction, acceleration towards the wall
    assert gx[-1] == 0.0 and gy[-1] == 0.0


def test_dam_break_run_up_stays_in_the_tank():
    # Before walls were made push-only this run failed at t = 0.228 s: the run-up jet on
    # the far wall, pulled by wall suction, was bent over the wall top and out of the tank.
    r = run("dambreak", "delta-isph", resolution=16, t_end=0.3)
    s, m = r.state, r.model
    assert r.summary()["status"] == "completed"
    f = s.is_fluid
    length = r.scene.length
    assert np.all((s.x[f] > 0.0) & (s.x[f] < length)), "fluid inside a side wall"
    assert np.all(s.y[f] > 0.0), "fluid below the floor"
