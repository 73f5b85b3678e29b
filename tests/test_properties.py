"""Property-based tests (hypothesis): operator identities on random particle sets, and scene
construction over random sizes, resolutions and probe positions. Derandomised, so a run is
repeatable; a failure prints the smallest example it found."""
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from isph_teach.sph import operators as op
from isph_teach.sph.neighbours import find_pairs
from isph_teach.scenes import make_scene
from isph_teach.scenes.geometry import hexagonal_spacing

PROPERTY = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def _particles(n, jitter, h_factor, seed):
    rng = np.random.default_rng(seed)
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    x = x + rng.uniform(-jitter, jitter, x.size) * dx
    y = y + rng.uniform(-jitter, jitter, y.size) * dx
    vol = dx * dx * rng.uniform(0.8, 1.2, x.size)
    return x, y, vol, find_pairs(x, y, h_factor * dx), rng


@PROPERTY
@given(n=st.integers(4, 16), jitter=st.floats(0.0, 0.45), h_factor=st.floats(1.0, 2.0),
       seed=st.integers(0, 2**31))
def test_adjointness_and_constants_on_random_sets(n, jitter, h_factor, seed):
    x, y, vol, pairs, rng = _particles(n, jitter, h_factor, seed)
    p = rng.normal(size=x.size)
    ux, uy = rng.normal(size=x.size), rng.normal(size=x.size)
    d = op.divergence_minus(pairs, vol, ux, uy)
    gx, gy = op.gradient_plus(pairs, vol, p)
    lhs, rhs = np.sum(vol * p * d), -np.sum(vol * (ux * gx + uy * gy))
    assert abs(lhs - rhs) <= 1e-12 * (np.sum(np.abs(vol * p * d)) + 1e-300)
    # G- and D- of a constant vanish on any particle set, truncated or not
    c = np.full(x.size, 3.7)
    assert np.allclose(op.gradient_minus(pairs, vol, c), 0.0, atol=1e-12)
    assert np.allclose(op.divergence_minus(pairs, vol, c, -c), 0.0, atol=1e-12)
    # the Brookshaw Laplacian is exactly zero on a constant and sums to zero weighted by
    # volume (pairwise antisymmetric fluxes)
    lap = op.laplacian_brookshaw(pairs, vol, p)
    assert abs(np.sum(vol * lap)) <= 1e-10 * np.sum(np.abs(vol * lap))


@PROPERTY
@given(n=st.integers(6, 16), jitter=st.floats(0.0, 0.3), seed=st.integers(0, 2**31),
       a=st.floats(-5, 5), b=st.floats(-5, 5))
def test_renormalised_gradient_is_exact_for_linear_fields(n, jitter, seed, a, b):
    x, y, vol, pairs, _ = _particles(n, jitter, 1.3, seed)
    gx, gy = op.gradient_minus(pairs, vol, a * x + b * y + 1.0)
    L = op.renormalisation_matrices(pairs, vol)
    active = ~((L[:, 0] == 1) & (L[:, 1] == 0) & (L[:, 2] == 0) & (L[:, 3] == 1))
    gxr = L[:, 0] * gx + L[:, 1] * gy
    gyr = L[:, 2] * gx + L[:, 3] * gy
    assert active.any()
    assert np.allclose(gxr[active], a, atol=1e-9 * (1 + abs(a) + abs(b)))
    assert np.allclose(gyr[active], b, atol=1e-9 * (1 + abs(a) + abs(b)))


def _no_overlap(state, dx):
    pairs = find_pairs(state.x, state.y, 0.3 * dx)
    return len(pairs.nbr) == 0      # no two particles closer than 0.6 dx (support 2h)


@PROPERTY
@given(res=st.integers(4, 30), width=st.floats(0.2, 3.0), depth=st.floats(0.2, 3.0),
       packing=st.sampled_from(["hexagonal", "square"]))
def test_hydrostatic_tanks_build_cleanly(res, width, depth, packing):
    dx = depth / res
    if width / dx < 4:              # exactly these tanks are refused, with the reason
        with pytest.raises(ValueError, match="fewer than 4 particles.*widen it"):
            make_scene("hydrostatic", res, width=width, depth=depth, packing=packing)
        return
    sc = make_scene("hydrostatic", res, width=width, depth=depth, packing=packing)
    model, state = sc.build(3)
    f = state.is_fluid
    W, H = sc.lattice_width, sc.lattice_depth
    column, row = hexagonal_spacing(sc.dx) if packing == "hexagonal" else (sc.dx, sc.dx)
    assert _no_overlap(state, sc.dx)
    assert np.all((state.x[f] > 0) & (state.x[f] < W) & (state.y[f] > 0) & (state.y[f] < H))
    assert abs(W - width) <= 0.5 * column + 1e-12 and abs(H - depth) <= 0.5 * row + 1e-12
    # every particle carries dx^2: the water built fills the tank built
    assert state.n_fluid * sc.dx**2 == pytest.approx(W * H, rel=1e-9)
    # the pressure vanishes half a row above the top row
    assert sc.exact_pressure(state.y[f].max() + 0.5 * row) == pytest.approx(0.0, abs=1e-9 * sc.rho * sc.g * H)
    # the walls (3 dx deep here) are below the water and at both sides
    w = ~f
    assert state.y[w].min() < -2 * sc.dx and state.x[w].min() < -2 * sc.dx
    assert state.x[w].max() > W + 2 * sc.dx


@PROPERTY
@given(res=st.integers(4, 24), a=st.floats(0.02, 2.0), aspect=st.floats(0.5, 3.0),
       extra=st.floats(1.5, 6.0), px=st.floats(0.0, 1.0), py=st.floats(0.0, 1.0),
       gx=st.floats(-0.5, 1.5))
def test_dambreak_scenes_and_probe_positions(res, a, aspect, extra, px, py, gx):
    length = extra * a
    height = 1.5 * aspect * a
    probes = json.dumps([["P1", px * length, py * height]])
    gauges = json.dumps([["H1", gx * length]])
    kw = dict(column_width=a, aspect=aspect, tank_length=length, probes=probes, gauges=gauges)
    if not 0.0 <= gx <= 1.0 and length >= a + 4 * a / res:
        with pytest.raises(ValueError, match="gauge H1"):
            make_scene("dambreak", res, **kw)
        return
    try:
        sc = make_scene("dambreak", res, **kw)
    except ValueError as exc:       # a tank too short for the column at this resolution
        assert "tank_length" in str(exc) and "column_width" in str(exc)
        return
    model, state = sc.build(3)
    f = state.is_fluid
    assert _no_overlap(state, sc.dx)
    assert np.all((state.x[f] > 0) & (state.x[f] < a + 1e-12) & (state.y[f] > 0))
    assert state.n_fluid == round(a / sc.dx) * round(aspect * a / sc.dx)
    pressure, heights = sc.probe_locations()
    assert [p[0] for p in pressure] == ["P1"] and [g[0] for g in heights] == ["H1"]


@pytest.mark.parametrize("where", [[["P1", -0.01, 0.01]], [["P1", 0.1, 1.0]],
                                   [["P1", 0.3, -0.001]]])
def test_a_pressure_probe_outside_the_tank_is_refused(where):
    # the tank is [0, 4 a] x [0, 3 a] by default (a = 0.05715 m)
    with pytest.raises(ValueError, match="probe P1 at .* is outside the tank"):
        make_scene("dambreak", 8, probes=json.dumps(where))
    make_scene("dambreak", 8, probes=json.dumps([["P1", 0.2, 0.01]]))     # inside: fine
