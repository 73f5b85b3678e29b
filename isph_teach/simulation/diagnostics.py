"""Whole-field diagnostics of a configuration: pressure noise, kinetic energy, volume."""
import numpy as np

from ..sph.neighbours import find_pairs
from ..sph.operators import kernel_sum, position_divergence, shepard_average


def pressure_noise(state, pairs, model, active):
    """RMS over the fluid of (p - Shepard-smoothed p), divided by the scene's pressure scale.

    The average runs over fluid and ``active`` (pressure-carrying) wall neighbours. A
    checkerboard raises it; a smooth field, even a steep one, barely does.
    """
    f = state.is_fluid
    smooth = shepard_average(pairs, state.vol, state.p, model.w0, f | active)
    return float(np.sqrt(np.mean((state.p[f] - smooth[f]) ** 2)) / model.pressure_scale)


def kinetic_energy(state, rho):
    f = state.is_fluid
    return float(0.5 * rho * np.sum(state.vol[f] * (state.ux[f] ** 2 + state.uy[f] ** 2)))


def energy_scale(model, n_fluid):
    """E = rho * fluid area * U^2 (U = ``model.speed_scale``): the stability scan calls a run
    bounded while its kinetic energy stays below it."""
    u = model.speed_scale
    return model.rho * n_fluid * model.dx**2 * u * u


def interior_kernel_sum(state, model, threshold=1.5):
    """Mean of C_i = sum_j omega_j W_ij over interior fluid particles (div r >= threshold).

    With fixed particle volumes, 1 / C measures the volume a particle really occupies; the
    run's ``volume_change`` is C(start) / C(end) - 1 (positive: the fluid expanded).
    """
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, model.periodic)
    everyone = np.ones(state.n, np.bool_)
    c = kernel_sum(pairs, state.vol, model.w0, everyone)
    interior = state.is_fluid & (position_divergence(pairs, state.vol) >= threshold)
    if not interior.any():
        interior = state.is_fluid
    return float(np.mean(c[interior]))
