"""The optional kinematic wall contact (schemes/wall_contact.py)."""
import numpy as np
import pytest

from isph_teach import make_scene, make_scheme, run
from isph_teach.cli import main
from isph_teach.schemes.wall_contact import limit_wall_approach
from isph_teach.sph.neighbours import find_pairs


def _tank_with_one_falling_particle(speed, dt, height):
    """A hydrostatic tank (square lattice) whose first fluid particle above the floor's
    middle is put ``height`` dx above the first wall layer, moving at ``speed`` (ux, uy);
    the rest of the fluid at rest. Returns model, state, that particle, its u^n and r*."""
    model, state = make_scene("hydrostatic", 16, packing="square").build(3)
    f = np.nonzero(state.is_fluid)[0]
    walls = np.nonzero(~state.is_fluid)[0]
    y_wall = state.y[walls][state.y[walls] < 0].max()          # the first wall layer
    x_mid = 0.5 * (state.x[f].min() + state.x[f].max())
    i = f[np.argmin(np.abs(state.x[f] - x_mid) + np.abs(state.y[f] - state.y[f].min()))]
    w = walls[np.argmin(np.hypot(state.x[walls] - state.x[i], state.y[walls] - y_wall))]
    state.x[i] = state.x[w]
    state.y[i] = y_wall + height * model.dx
    state.ux[:] = 0.0
    state.uy[:] = 0.0
    state.ux[i], state.uy[i] = speed
    un_x, un_y = state.ux.copy(), state.uy.copy()
    state.x[i] += dt * un_x[i]                                  # r* = r^n + dt u^n (eq. 1)
    state.y[i] += dt * un_y[i]
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    start = (state.x[i] - dt * un_x[i], state.y[i] - dt * un_y[i])
    return model, state, i, (un_x, un_y), start


def _closest_wall(state, x, y):
    walls = ~state.is_fluid
    return float(np.min(np.hypot(state.x[walls] - x, state.y[walls] - y)))


def test_a_particle_about_to_enter_the_wall_ends_the_step_at_the_contact_distance():
    dt = 1e-3
    # 1 dx above the first wall layer, falling at 30 dx per second: 0.03 dx a step would be
    # fine, 0.9 dx / dt would pass the wall face
    for fall, expect_change in ((0.03, False), (0.9, True)):
        model, state, i, un, r0 = _tank_with_one_falling_particle(
            (0.2 * model_dx(), -fall * model_dx() / 1e-3), dt, 1.0)
        pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
        before = state.ux.copy(), state.uy.copy()
        n = limit_wall_approach(state, pairs, *un, dt, 0.75, model.dx)
        x1, y1 = r0[0] + dt * state.ux[i], r0[1] + dt * state.uy[i]     # r^n + dt u^{n+1}
        if not expect_change:
            assert n == 0 and state.uy[i] == before[1][i] and state.ux[i] == before[0][i]
            continue
        assert n == 1
        assert _closest_wall(state, x1, y1) >= 0.75 * model.dx * (1 - 1e-9)
        assert _closest_wall(state, x1, y1) == pytest.approx(0.75 * model.dx, rel=1e-6)
        others = np.arange(state.n) != i
        assert np.array_equal(state.uy[others], before[1][others])


def test_the_tangential_velocity_is_kept_and_a_particle_moving_away_is_left_alone():
    dt = 1e-3
    dx = model_dx()
    # down and sideways from right above a wall particle: the normal to it is vertical, so
    # only the vertical component goes, down to the allowed (1 - 0.75) dx / dt; the next wall
    # particles, sqrt(2) dx away, allow the rest
    model, state, i, un, r0 = _tank_with_one_falling_particle((0.1 * dx / dt, -0.5 * dx / dt),
                                                              dt, 1.0)
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    assert limit_wall_approach(state, pairs, *un, dt, 0.75, model.dx) == 1
    assert state.ux[i] == pytest.approx(0.1 * dx / dt, rel=1e-12)
    assert state.uy[i] == pytest.approx(-0.25 * dx / dt, rel=1e-9)
    # rising away from the wall: untouched
    model, state, i, un, r0 = _tank_with_one_falling_particle((0.3, 2.0), dt, 0.8)
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    assert limit_wall_approach(state, pairs, *un, dt, 0.75, model.dx) == 0
    assert (state.ux[i], state.uy[i]) == (0.3, 2.0)


def model_dx():
    return make_scene("hydrostatic", 16, packing="square").dx


def test_wall_contact_errors_speak_the_interface(capsys):
    with pytest.raises(ValueError, match=r"wall_contact must be 0 \(off\) or a distance in dx"):
        make_scheme("delta-isph", wall_contact=0.5)
    assert "wall contact (0.75 dx)" in make_scheme("isph", wall_contact=0.75).describe()
    with pytest.raises(SystemExit):
        main(["run", "hydrostatic", "--resolution", "8", "--wall-contact", "0.6"])
    assert ("--wall-contact must be 0 (off) or a distance in dx in (0.707, 1], got '0.6'"
            in capsys.readouterr().err)


def test_spheric2_holds_without_the_mirror_with_the_wall_contact():
    """SPHERIC Test 2 at H/dx 16 without the mirror (the scene's default): the paper's scheme
    runs away before 6 s (tests/test_pair_separation.py); with the wall contact alone
    (0.75 dx) it reaches 6 s, the contact acting where the mirror acted, and no particle in
    a wall."""
    r = run("spheric2", "delta-isph", resolution=16, t_end=6.0, wall_contact=0.75,
            pair_separation=0.0, volume_correction=0.0)
    s = r.summary()
    assert s["status"] == "completed" and s["wall_corrections"] == 0
    assert s["wall_contacts"] == r.history_arrays()["wall_contacts"].sum() > 0
    st = r.state
    assert st.y[st.is_fluid].min() > 0.0           # none below the floor's face
