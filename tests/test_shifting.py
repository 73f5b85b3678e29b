"""Particle shifting: the Taylor velocity correction and how shifting defaults resolve."""
import numpy as np
import pytest

from isph_teach.sph.neighbours import find_pairs
from isph_teach.scenes import make_scene
from isph_teach.schemes import make_scheme
from isph_teach.schemes.shifting import shift_positions
from isph_teach.sph.state import make_state


def _disordered_box(n=20, seed=3):
    rng = np.random.default_rng(seed)
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    x = x + rng.uniform(-0.2, 0.2, x.size) * dx
    y = y + rng.uniform(-0.2, 0.2, y.size) * dx
    return x, y, dx


class _Model:
    def __init__(self, dx):
        self.dx, self.h = dx, 1.3 * dx


@pytest.mark.parametrize("correct", [True, False])
def test_velocity_correction_carries_a_linear_field_to_the_new_position(correct):
    x, y, dx = _disordered_box()
    ux, uy = 1.0 + 2.0 * x - 0.5 * y, -1.0 + 0.3 * x + 0.7 * y
    state = make_state((x, y), (ux, uy), np.zeros_like(x), (np.zeros(0), np.zeros(0)),
                       np.zeros(0), dx)
    model = _Model(dx)
    pairs = find_pairs(state.x, state.y, model.h)
    x0, y0 = state.x.copy(), state.y.copy()
    moved = shift_positions(state, pairs, model, 10.0, 0.02, None, correct)
    assert 0.01 < moved <= 0.2 + 1e-12          # it moved, and never beyond the cap
    inner = (x0 > 0.25) & (x0 < 0.75) & (y0 > 0.25) & (y0 < 0.75)
    ex, ey = 1.0 + 2.0 * state.x - 0.5 * state.y, -1.0 + 0.3 * state.x + 0.7 * state.y
    err = np.max(np.hypot(state.ux - ex, state.uy - ey)[inner])
    shift = np.max(np.hypot(state.x - x0, state.y - y0)[inner])
    if correct:
        assert err < 1e-10                        # renormalised gradient: exact for linear u
    else:
        assert err > 0.5 * shift                  # the old velocity, at the new place


def test_shifting_defaults_resolve_from_scheme_then_scene():
    tg = make_scene("taylor-green", 10)
    hydro = make_scene("hydrostatic", 10)
    d = make_scheme("delta-isph").resolved(hydro)
    assert d.shifting is False
    b = make_scheme("brookshaw-isph").resolved(hydro)
    assert b.shifting and b.shifting_coefficient == 2.0 and not b.shifting_correct_velocity
    t = make_scheme("delta-isph").resolved(tg)
    assert t.shifting and t.shifting_coefficient == 10.0 and t.shifting_correct_velocity
    # what the user sets is kept
    off = make_scheme("delta-isph", shifting=False).resolved(tg)
    assert off.shifting is False
    mine = make_scheme("delta-isph", shifting_coefficient=3.0).resolved(tg)
    assert mine.shifting and mine.shifting_coefficient == 3.0
    with pytest.raises(ValueError, match="shifting_coefficient"):
        make_scheme("delta-isph", shifting_coefficient=-1.0)
