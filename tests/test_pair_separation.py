"""The optional pair separation (schemes/pair_separation.py)."""
import math

import numpy as np
import pytest

from isph_teach import PAPER_ONLY, make_scene, make_scheme, run
from isph_teach.cli import main
from isph_teach.schemes.pair_separation import MAX_SHIFT_DX, XU_COEFFICIENT, separate_pairs
from isph_teach.sph.neighbours import find_pairs


def _tank():
    model, state = make_scene("hydrostatic", 16, packing="square").build(3)
    state.ux[state.is_fluid] = 1.0          # U_max = 1 m/s
    return model, state


def test_a_close_pair_is_pushed_apart_and_nothing_else_moves():
    model, state = _tank()
    dx, dt, f = model.dx, 1e-3, np.nonzero(state.is_fluid)[0]
    i, j = f[40], f[41]                       # neighbours in a column, dx apart
    state.y[j] = state.y[i] + 0.3 * dx        # now 0.3 dx apart
    before = state.x.copy(), state.y.copy()
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    moved = separate_pairs(state, pairs, model, 0.5, dt)
    # the law: C U dt (rc^2 / r^2 - 1) along r_ij, for the one neighbour inside rc = 0.5 dx
    shift = XU_COEFFICIENT * 1.0 * dt * (0.25 / 0.09 - 1.0)
    assert state.y[j] - before[1][j] == pytest.approx(shift, rel=1e-9)
    assert before[1][i] - state.y[i] == pytest.approx(shift, rel=1e-9)
    assert state.x[i] == before[0][i] and state.x[j] == before[0][j]
    others = np.ones(state.n, bool)
    others[[i, j]] = False
    assert moved == 2 and np.array_equal(state.y[others], before[1][others])
    assert np.array_equal(state.x[others], before[0][others])


def test_coincident_particles_are_pushed_apart_by_index_and_the_shift_is_capped():
    model, state = _tank()
    f = np.nonzero(state.is_fluid)[0]
    i, j = f[40], f[41]
    state.x[j], state.y[j] = state.x[i], state.y[i]
    x_before = state.x[i]
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    separate_pairs(state, pairs, model, 0.5, 1e-3)
    cap = MAX_SHIFT_DX * model.dx
    assert state.x[i] - x_before == pytest.approx(cap) and x_before - state.x[j] == pytest.approx(cap)


def test_a_wall_particle_pushes_but_never_moves():
    model, state = _tank()
    w = np.nonzero(~state.is_fluid)[0]
    f = np.nonzero(state.is_fluid)[0][0]      # the fluid particle in the bottom-left corner
    k = w[np.argmin(np.hypot(state.x[w] - state.x[f], state.y[w] - state.y[f]))]
    state.x[f], state.y[f] = state.x[k] + 0.2 * model.dx, state.y[k]
    walls = state.x[w].copy(), state.y[w].copy()
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    separate_pairs(state, pairs, model, 0.5, 1e-3)
    assert state.x[f] > state.x[k] + 0.2 * model.dx
    assert np.array_equal(state.x[w], walls[0]) and np.array_equal(state.y[w], walls[1])


def test_the_dam_break_keeps_its_particles_apart():
    """Dam break, 16 particles per column width, to T = 8: the closest fluid pair comes
    within 0.001 dx without the separation and stays beyond 0.1 dx with it (0.5 dx)."""
    t_end = 8 / math.sqrt(2 * 9.81 / 0.05715)
    plain = run("dambreak", "delta-isph", resolution=16, t_end=t_end, **PAPER_ONLY).summary()
    apart = run("dambreak", "delta-isph", resolution=16, t_end=t_end,
                **dict(PAPER_ONLY, pair_separation=0.5))
    s = apart.summary()
    assert plain["min_fluid_distance_dx"] < 0.01
    assert s["status"] == "completed" and s["min_fluid_distance_dx"] > 0.1
    assert s["particles_separated"] == apart.history_arrays()["particles_separated"].sum() > 0


def test_pair_separation_errors_speak_the_interface(capsys):
    with pytest.raises(ValueError, match=r"pair_separation must be a distance in dx in \[0, 1\]"):
        make_scheme("delta-isph", pair_separation=1.5)
    assert "pair separation (0.5 dx)" in make_scheme("isph", pair_separation=0.5).describe()
    with pytest.raises(SystemExit):
        main(["run", "hydrostatic", "--resolution", "8", "--pair-separation", "2"])
    assert "--pair-separation must be a number in [0, 1], got '2'" in capsys.readouterr().err


def test_spheric2_holds_without_the_mirror_at_coarse_resolution_only_with_both_options():
    """SPHERIC Test 2 at H/dx 16 without the mirror (the scene's default): the paper's scheme
    (PAPER_ONLY) runs away after the impact (t > 1 s) and before 6 s; with pair separation
    (0.5 dx) and the volume correction (beta = 0.02) but no wall contact it reaches 6 s with
    its particles apart and its volume kept (at H/dx 64 it does not: the issue's note). When
    the runaway comes depends on the machine's rounding (1.26 s on an Intel Xeon, 2.50 s on
    an AMD EPYC), so only the window is tested."""
    from isph_teach import PAPER_ONLY
    from isph_teach.simulation.errors import SimulationError
    with pytest.raises(SimulationError, match="ran away") as err:
        run("spheric2", "delta-isph", resolution=16, t_end=6.0, **PAPER_ONLY)
    assert 1.0 < err.value.result.failure_t < 6.0
    r = run("spheric2", "delta-isph", resolution=16, t_end=6.0, wall_contact=0.0,
            pair_separation=0.5, volume_correction=0.02)
    s = r.summary()
    assert s["status"] == "completed" and s["wall_corrections"] == 0
    assert s["min_fluid_distance_dx"] > 0.1 and abs(s["volume_change"]) < 0.02
    if "rms_error" in s["H2"]:                  # with the experiment in shared/reference
        assert s["H2"]["rms_error"] < 0.05
