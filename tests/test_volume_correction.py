"""The optional volume correction of the pressure equation (pressure/volume_correction.py)."""
import json
import math

import numpy as np
import pytest

from isph_teach import PAPER_ONLY, make_scene, make_scheme, run
from isph_teach.cli import main
from isph_teach.pressure.volume_correction import FULL_SUPPORT, volume_correction_rhs
from isph_teach.simulation.diagnostics import interior_kernel_sum
from isph_teach.sph.neighbours import find_pairs
from isph_teach.sph.operators import kernel_sum, position_divergence


def test_the_term_asks_spread_out_water_to_converge_and_leaves_the_surface_alone():
    """Water spread 5 % in each direction: C_i falls to about C_0 / 1.1, and the term is
    rho beta (C_i - C_0) / (C_0 dt^2) < 0 on full-support fluid rows only, although div r
    fell below 1.9 everywhere (the support test is on div r C_0 / C)."""
    model, state = make_scene("hydrostatic", 16).build(3)
    c0 = interior_kernel_sum(state, model, FULL_SUPPORT)
    f = state.is_fluid
    state.x[f] *= 1.05
    state.y[f] *= 1.05
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, None)
    fixed = np.zeros(state.n, np.bool_)
    rho, dt, beta = 1000.0, 1e-3, 0.05
    rhs = volume_correction_rhs(pairs, state.vol, f, fixed, model.w0, rho, dt, beta, c0)
    c = kernel_sum(pairs, state.vol, model.w0, np.ones(state.n, np.bool_))
    full = f & (position_divergence(pairs, state.vol) * c0 / c >= FULL_SUPPORT)
    deep = f & (state.x > 0.3) & (state.x < 0.7) & (state.y > 0.2) & (state.y < 0.6)
    assert not np.any(deep & (position_divergence(pairs, state.vol) >= FULL_SUPPORT))
    assert deep.sum() > 20 and np.all(full[deep])
    assert np.allclose(rhs[full], rho * beta * (c[full] - c0) / (c0 * dt * dt), rtol=1e-13)
    assert np.all(rhs[deep] < 0)
    assert np.all(c[deep] / c0 == pytest.approx(1 / 1.05**2, rel=0.02))
    assert np.all(rhs[~full] == 0.0) and (f & ~full).sum() > 10      # the surface rows


def test_the_dam_break_keeps_its_volume_with_the_correction():
    """Dam break, 16 particles per column width, to T = 8: without the term the water ends
    2.2 % spread out (volume_change, from the interior kernel sum); with beta = 0.02 within
    0.5 %, the front unchanged within 0.005 (against the MPS front, where it is found)."""
    out = {}
    for beta in (0.0, 0.02):
        r = run("dambreak", "delta-isph", resolution=16, t_end=8 / math.sqrt(2 * 9.81 / 0.05715),
                **dict(PAPER_ONLY, volume_correction=beta))
        out[beta] = r.summary()
    assert out[0.0]["volume_change"] > 0.015
    assert abs(out[0.02]["volume_change"]) < 0.005
    if "front_vs_mps_max_abs_dZ" in out[0.0]:
        assert out[0.02]["front_vs_mps_max_abs_dZ"] == pytest.approx(
            out[0.0]["front_vs_mps_max_abs_dZ"], abs=0.005)


def test_the_tank_at_rest_stays_at_rest_with_the_correction():
    r = run("hydrostatic", "delta-isph", resolution=16, t_end=2.0, volume_correction=0.05)
    s = r.summary()
    assert s["max_speed_over_run"] / math.sqrt(9.81) < 0.01 and s["max_displacement_dx"] < 0.2


def test_volume_correction_errors_speak_the_interface(capsys):
    with pytest.raises(ValueError, match=r"volume_correction must be a number in \[0, 1\]"):
        make_scheme("delta-isph", volume_correction=2.0)
    assert "volume correction (beta=0.1)" in make_scheme("isph", volume_correction=0.1).describe()
    with pytest.raises(SystemExit):
        main(["run", "hydrostatic", "--resolution", "8", "--volume-correction", "-1"])
    assert "--volume-correction must be a number in [0, 1], got '-1'" in capsys.readouterr().err


def test_the_per_time_form_scales_beta_with_the_step():
    """per-step: beta; per-time: beta dt / dt_ref, dt_ref = 0.3 sigma / U (equal at dt_ref)."""
    from isph_teach.pressure.volume_correction import REFERENCE_CFL, step_fraction
    from isph_teach import TimeStepRule
    assert REFERENCE_CFL == TimeStepRule().cfl
    sigma, speed = 0.01, 2.0
    dt_ref = 0.3 * sigma / speed
    assert step_fraction(0.02, "per-step", 0.1 * dt_ref, sigma, speed) == 0.02
    assert step_fraction(0.02, "per-time", dt_ref, sigma, speed) == pytest.approx(0.02)
    assert step_fraction(0.02, "per-time", 0.25 * dt_ref, sigma, speed) == pytest.approx(0.005)
    with pytest.raises(ValueError, match="speed scale > 0"):
        step_fraction(0.02, "per-time", dt_ref, sigma, 0.0)
    with pytest.raises(ValueError, match="volume_correction_form must be one of per-step, per-time"):
        make_scheme("delta-isph", volume_correction=0.02, volume_correction_form="per-second")
    s = make_scheme("delta-isph", volume_correction=0.02)
    assert s.volume_correction_form == "per-time"                     # the default
    assert "volume correction (beta=0.02)" in s.describe()
    s = make_scheme("delta-isph", volume_correction=0.02, volume_correction_form="per-step")
    assert "volume correction (beta=0.02, per step)" in s.describe()


def test_a_smaller_cfl_number_holds_spheric2_with_the_per_time_form(capsys, tmp_path):
    """SPHERIC Test 2 at H/dx 16, the three options, no mirror, CFL 0.15 (half the default) to
    5 s: with the per-step form the correction's 1/dt^2 pressure and the adaptive step feed
    each other and the run ran away at 1.3 s (on an AMD EPYC; when depends on the rounding,
    so that is not tested); with the per-time form it completes, particles apart and volume
    kept. Also through the CLI flag."""
    from isph_teach import TimeStepRule
    r = run("spheric2", "delta-isph", resolution=16, t_end=5.0, timestep=TimeStepRule(cfl=0.15),
            params={"wall_safeguard": "off"}, wall_contact=0.75, pair_separation=0.5,
            volume_correction=0.02)          # the per-time form, the default
    s = r.summary()
    assert s["status"] == "completed" and s["wall_corrections"] == 0
    assert s["min_fluid_distance_dx"] > 0.1 and abs(s["volume_change"]) < 0.01
    dt = r.history_arrays()["dt"]
    assert dt[1:].min() > 0.05 * dt[1:].max()       # no collapse of the step
    with pytest.raises(SystemExit):
        main(["run", "hydrostatic", "--resolution", "8", "--volume-correction-form", "hourly"])
    assert "--volume-correction-form: invalid choice" in capsys.readouterr().err
    assert main(["run", "hydrostatic", "--resolution", "8", "--t-end", "0.01", "--quiet",
                 "--volume-correction", "0.02", "--volume-correction-form", "per-step",
                 "--out", str(tmp_path / "r")]) == 0
    scheme = json.loads((tmp_path / "r" / "parameters.json").read_text())["scheme"]
    assert scheme["volume_correction_form"] == "per-step"


def test_a_runaway_with_the_per_step_form_says_that_a_smaller_cfl_may_not_help():
    """The runaway message of an adaptive-step run with the per-step correction names the
    per-time form; without the correction, with the per-time form or at a fixed step it does
    not (a real run whose speed bound is set so low that the first step trips it)."""
    from isph_teach import TimeStepRule
    from isph_teach.simulation.errors import SimulationError

    def message(**options):
        with pytest.raises(SimulationError, match="ran away") as err:
            run("dambreak", "delta-isph", resolution=8, t_end=0.05, max_speed_factor=1e-4,
                **options)
        return str(err.value)
    hint = "volume_correction_form='per-time' (--volume-correction-form per-time)"
    assert hint in message(volume_correction=0.02, volume_correction_form="per-step")
    assert hint not in message()
    assert hint not in message(volume_correction=0.02)     # the per-time form, the default
    assert hint not in message(volume_correction=0.02, volume_correction_form="per-step",
                               timestep=TimeStepRule(dt=1e-3))
