"""One time step, shared by every scheme (De Leffe et al., eqs. 1-7; eqs. 8-12 through the
scheme's declarations, :mod:`isph_teach.schemes.base`).

The Delta t factors missing from the printed eqs. (6) and (8) are restored: G+{p}/rho and
eq. (8)'s term are accelerations.

1. :func:`predict_positions` -- r* = r^n + dt u^n (eq. 1), neighbours at r*;
2. :func:`predict_velocity` -- u* = u^n + dt (nu L{u^n} + g [+ the scheme's eq. 8 term])
   (eq. 2);
3. the scheme's pressure equation at r* (eq. 3, or eq. 11), solved for p^{n+1};
4. :func:`correct_velocity` -- u^{n+1} = u* - (dt / rho) G{p^{n+1}} on the fluid (eq. 6,
   G the scheme's gradient, G+ by default);
5. :func:`update_positions` -- r^{n+1} = r* + dt (u^{n+1} - u^n) (eq. 7), then the optional
   pair separation and shifting (before it, the optional wall contact limits u^{n+1}).
"""
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..pressure.assembly import Scratch
from ..pressure.volume_correction import step_fraction, volume_correction_rhs
from ..pressure.wall_rows import wall_levels
from ..solvers.linear import solve_linear
from ..solvers.two_level import cell_aggregates
from ..sph import operators as op
from ..sph.neighbours import find_pairs
from .pair_separation import separate_pairs
from .shifting import shift_positions
from .wall_contact import limit_wall_approach


@dataclass
class StepRecord:
    """What one step did; the run keeps one per step."""

    step: int
    t: float
    dt: float
    ppe_iterations: int
    ppe_residual: float
    ppe_converged: bool
    ppe_method: str
    n_surface: int
    max_divergence: float
    residual_history: list
    ppe_preconditioner: str = ""
    particles_removed: int = 0      # fluid particles that left an outflow domain (the loop)
    particles_separated: int = 0    # fluid particles moved apart by pair_separation
    wall_contacts: int = 0          # fluid particles slowed by wall_contact


def predict_positions(state, model, dt):
    """Eq. (1): r* = r^n + dt u^n on the fluid (walls do not move), wrapped into a periodic
    box. Returns the velocities u^n (copies), which the later steps need."""
    f = state.is_fluid
    un_x, un_y = state.ux.copy(), state.uy.copy()
    state.x[f] += dt * un_x[f]
    state.y[f] += dt * un_y[f]
    model.wrap(state)
    return un_x, un_y


def predict_velocity(state, model, scheme, pairs, un_x, un_y, dt):
    """Eq. (2): u* = u^n + dt (nu L{u^n} + g), plus dt times the scheme's momentum term
    (eq. 8 for delta-isph), on the fluid; 0 on walls. L is Morris' viscous Laplacian (wall
    neighbours included for no-slip walls)."""
    f = state.is_fluid
    vol = state.vol
    ax = np.zeros(state.n)
    ay = np.zeros(state.n)
    if model.nu > 0:
        include = None if model.no_slip else f
        lx, ly = op.laplacian_morris(pairs, vol, un_x, un_y, include)
        ax += model.nu * lx
        ay += model.nu * ly
    extra = scheme.momentum_diffusion(pairs, vol, un_x, un_y, state.p, model)
    if extra is not None:
        ax += extra[0]
        ay += extra[1]
    ax += model.g[0]
    ay += model.g[1]
    return np.where(f, un_x + dt * ax, 0.0), np.where(f, un_y + dt * ay, 0.0)


def correct_velocity(state, ux_s, uy_s, gx, gy, rho, dt):
    """Eq. (6) with its dt: u^{n+1} = u* - (dt / rho) G{p} on the fluid, 0 on walls."""
    f = state.is_fluid
    state.ux[:] = np.where(f, ux_s - dt / rho * gx, 0.0)
    state.uy[:] = np.where(f, uy_s - dt / rho * gy, 0.0)


def update_positions(state, un_x, un_y, dt):
    """Eq. (7): r^{n+1} = r* + dt (u^{n+1} - u^n) on the fluid (= r^n + dt u^{n+1})."""
    f = state.is_fluid
    state.x[f] += dt * (state.ux[f] - un_x[f])
    state.y[f] += dt * (state.uy[f] - un_y[f])


def neighbours_and_levels(state, model, scheme):
    """The neighbour pairs of ``state`` and the wall levels of its pressure system
    (:func:`~isph_teach.pressure.wall_rows.wall_levels`). Wall particles beyond the scheme's
    reach into the walls (``wall_reach`` supports from the water) get no neighbour list of
    their own: nothing reads it (``find_pairs``; e.g. the dam-break tank's lid)."""
    f = state.is_fluid
    pairs = find_pairs(state.x, state.y, model.h, model.kernel_code, model.periodic,
                       fluid=f if model.has_walls else None, reach=scheme.wall_reach)
    level = wall_levels(pairs.start, pairs.nbr, f, scheme.wall_reach == 2) if model.has_walls \
        else np.zeros(state.n, np.int64)
    return pairs, level


def _predict(state, model, scheme, dt, workspace=None, aggregates=None):
    """Steps 1-3 up to the assembled pressure system (they move ``state``'s fluid to r*).
    Returns a dict of what the rest of the step needs. ``workspace``: see :func:`advance`.
    ``aggregates``: attach the two-level preconditioner's cell aggregates to the system
    (None: only when the scheme's solver will use them)."""
    f = state.is_fluid
    vol = state.vol
    un_x, un_y = predict_positions(state, model, dt)
    pairs, level = neighbours_and_levels(state, model, scheme)
    t_pairs = time.perf_counter()
    ux_s, uy_s = predict_velocity(state, model, scheme, pairs, un_x, un_y, dt)
    surface = None
    if scheme.needs_free_surface(model):
        surface = f & (op.position_divergence(pairs, vol) < scheme.free_surface_threshold)
    if workspace is not None and "scratch" not in workspace:
        workspace["scratch"] = Scratch()
    system = scheme.pressure_equation().assemble(
        pairs, vol, f, level, ux_s, uy_s, model.rho, dt, model.g, surface=surface,
        hint=None if workspace is None else workspace.get("row_lengths"),
        scratch=None if workspace is None else workspace["scratch"])
    if workspace is not None:
        workspace["row_lengths"] = system.row_lengths
    if scheme.volume_correction > 0:
        if model.kernel_sum_reference is None:
            raise ValueError("volume_correction needs the initial kernel sum C_0: run() sets "
                             "model.kernel_sum_reference (simulation.diagnostics."
                             "interior_kernel_sum with threshold FULL_SUPPORT)")
        beta = step_fraction(scheme.volume_correction, scheme.volume_correction_form, dt,
                             model.sigma, model.speed_scale)
        system.b = system.b + volume_correction_rhs(
            pairs, vol, f, system.fixed, model.w0, model.rho, dt, beta,
            model.kernel_sum_reference)
    if aggregates is None:
        aggregates = scheme.solver_settings(model).preconditioner == "two-level"
    if aggregates:
        system.aggregates = cell_aggregates(state.x, state.y, ~system.fixed, model.dx)
    return dict(un_x=un_x, un_y=un_y, pairs=pairs, t_pairs=t_pairs, ux_s=ux_s, uy_s=uy_s,
                surface=surface, level=level, system=system)


def initial_guess(p, dt, workspace):
    """The solver's starting point: p^n extrapolated linearly in time from the last two
    steps, p^n + (dt / dt_prev) (p^n - p^{n-1}) (just p^n on a first step or without a
    ``workspace``). Fewer iterations than starting from p^n; a quadratic extrapolation
    amplifies isph's step-to-step checkerboard noise (data/bench/README.md)."""
    if workspace is None:
        return p
    prev, dt_prev = workspace.get("p_prev"), workspace.get("dt_prev")
    workspace["p_prev"], workspace["dt_prev"] = p.copy(), dt
    if prev is None or len(prev) != len(p):
        return p
    return p + (dt / dt_prev) * (p - prev)


class PredictedSystem(NamedTuple):
    """What :func:`build_pressure_system` gives with ``with_pairs=True``."""

    system: object      # the PressureSystem
    pairs: object       # the neighbour pairs at the predicted positions r*
    state: object       # a copy of the state moved to r* (eq. 1)


def build_pressure_system(state, model, scheme, dt, with_pairs=False):
    """The pressure system one step of ``scheme`` would solve from ``state`` (left
    unchanged): a :class:`~isph_teach.pressure.system.PressureSystem`. For studying the
    solvers on a given particle configuration (``isph-teach bench ppe``); it carries the
    two-level aggregates whatever the scheme's own preconditioner. ``with_pairs``: return
    a :class:`PredictedSystem` (system, pairs at r*, the predicted state) instead, e.g.
    ``system, pairs, moved = build_pressure_system(..., with_pairs=True)``."""
    moved = state.copy()
    pr = _predict(moved, model, scheme.resolved(), dt, aggregates=True)
    if with_pairs:
        return PredictedSystem(pr["system"], pr["pairs"], moved)
    return pr["system"]


def advance(state, model, scheme, dt, phases=None, workspace=None):
    """Advance ``state`` by one step of ``dt`` in place; return (StepRecord, pairs at r*,
    wall levels).

    ``scheme`` must be resolved (:meth:`Scheme.resolved`), as :func:`run` does.
    ``phases``, a dict, accumulates seconds spent in "neighbours", "operators" (all SPH
    sums, matrix assembly, shifting) and "ppe_solve". ``workspace``, a dict kept from step
    to step by the caller, lets a step reuse what the last one learnt: the pressure
    matrix's row lengths and the assembly's memory (speed only), and the last pressures,
    for the solver's starting point (:func:`initial_guess`; the result then moves within
    the solver tolerance)."""
    clock = time.perf_counter
    t_start = clock()
    if scheme.shifting is None:
        raise ValueError("advance() needs a resolved scheme: call scheme.resolved(scene)")
    f = state.is_fluid
    vol = state.vol
    pr = _predict(state, model, scheme, dt, workspace)
    un_x, un_y, pairs, t_pairs = pr["un_x"], pr["un_y"], pr["pairs"], pr["t_pairs"]
    ux_s, uy_s, surface, level = pr["ux_s"], pr["uy_s"], pr["surface"], pr["level"]
    system = pr["system"]
    t_solve = clock()
    guess = initial_guess(state.p, dt, workspace)
    p, info = solve_linear(system.A, system.b, x0=np.where(system.fixed, 0.0, guess),
                           settings=scheme.solver_settings(model), symmetric=system.symmetric,
                           mean_gauge=model.closed_box, aggregates=system.aggregates)
    t_solved = clock()
    p[system.fixed] = 0.0
    if model.closed_box:
        p[f] -= p[f].mean()
    state.p[:] = p
    gx, gy = scheme.velocity_gradient(pairs, vol, p, model)
    correct_velocity(state, ux_s, uy_s, gx, gy, model.rho, dt)
    contacts = 0
    if scheme.wall_contact > 0 and model.has_walls:
        contacts = limit_wall_approach(state, pairs, un_x, un_y, dt, scheme.wall_contact,
                                       model.dx)
    update_positions(state, un_x, un_y, dt)
    div_new = op.divergence_minus(pairs, vol, state.ux, state.uy)
    separated = 0
    if scheme.pair_separation > 0:
        separated = separate_pairs(state, pairs, model, scheme.pair_separation, dt)
    if scheme.shifting:
        shift_positions(state, pairs, model, scheme.shifting_coefficient, dt, surface,
                        scheme.shifting_correct_velocity)
    model.wrap(state)
    state.t += dt
    state.step += 1
    if phases is not None:
        t_end = clock()
        for key, sec in (("neighbours", t_pairs - t_start), ("ppe_solve", t_solved - t_solve),
                         ("operators", (t_solve - t_pairs) + (t_end - t_solved))):
            phases[key] = phases.get(key, 0.0) + sec
    rec = StepRecord(
        step=state.step, t=state.t, dt=dt, ppe_iterations=info.iterations,
        ppe_residual=info.residual, ppe_converged=info.converged, ppe_method=info.method,
        ppe_preconditioner=info.preconditioner,
        n_surface=int(system.surface.sum()),
        max_divergence=float(np.max(np.abs(div_new[f]))) if f.any() else 0.0,
        residual_history=info.history,
        particles_separated=separated,
        wall_contacts=contacts,
    )
    return rec, pairs, level
