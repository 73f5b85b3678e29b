"""Running a scene under a scheme: the time loop (:class:`TimeLoop`), :func:`run` and
:func:`resume`.

>>> from isph_teach import run
>>> result = run("hydrostatic", "delta-isph", resolution=16, t_end=0.5)  # doctest: +SKIP
>>> result.summary()["pressure_noise"]                                    # doctest: +SKIP
"""
import math
import os
import time
import warnings

import numpy as np

from ..pressure.wall_rows import wall_layers_needed
from ..scenes import make_scene
from ..scenes.base import Scene
from ..schemes import Scheme, advance, make_scheme
from ..schemes.timestep import TimeStepRule
from .checkpoint import load_checkpoint, write_checkpoint
from .diagnostics import interior_kernel_sum
from .errors import PressureSolveFailed, SimulationError
from .output import write_run
from .probes import ProbeSet
from .result import Result


def run(scene, scheme="delta-isph", *, resolution=None, t_end=1.0, timestep=None,
        snapshot_every=None, out_dir=None, progress=False, max_ppe_failures=5,
        params=None, checkpoint_every=None, max_speed_factor=10.0, **scheme_options):
    """Run ``scene`` (a Scene or a scene name) under ``scheme`` (a Scheme or a name).

    Parameters
    ----------
    resolution : particles per the scene's reference length (needed with a scene name).
    t_end : simulated time [s].
    timestep : TimeStepRule (default: the rule with its default constants).
    snapshot_every : simulated seconds between snapshots (default: the scene's
        ``snapshot_every``, else t_end / 10).
    out_dir : if given, summary.json, probes.csv, snapshots and parameters are written there.
    progress : show a progress bar (tqdm) when the run lasts more than two seconds.
    max_ppe_failures : raise PressureSolveFailed after this many unconverged solves.
    params : dict of scene parameters (with a scene name).
    checkpoint_every : simulated seconds between checkpoints (complete restartable states,
        ``out_dir/checkpoints/NNNNNN.pkl``; needs ``out_dir``); see :func:`resume`.
    max_speed_factor : a fluid speed above this many times the scene's velocity scale
        (the larger of its own scale and sqrt(pressure scale / rho)) stops the run.
    scheme_options : the scheme's options (delta=, alpha=, shifting=,
        solver=SolverSettings(...), ...; see :class:`isph_teach.schemes.Scheme`).

    Returns a :class:`Result`. A KeyboardInterrupt ends the run early: the result keeps
    what was computed up to the last completed step (``result.interrupted`` is True) and
    the outputs are still written. A run that goes wrong (NaN, a particle leaving the
    domain, a runaway speed, repeated pressure-solve failures) raises SimulationError at
    the first bad step; the result written to ``out_dir`` then holds the last good state
    (as its final snapshot) and a summary with ``status = "failed"``.
    """
    if not isinstance(scene, Scene):
        if resolution is None:
            raise ValueError("give a resolution with a scene name, e.g. resolution=24")
        scene = make_scene(scene, resolution, **(params or {}))
    if not isinstance(scheme, Scheme):
        scheme = make_scheme(scheme, **scheme_options)
    elif scheme_options:
        raise ValueError("give scheme options either in the Scheme object or as keywords of "
                         "run(), not both")
    scheme = scheme.resolved(scene)
    _check_positive("t_end", t_end)
    if int(max_ppe_failures) < 1:
        raise ValueError(f"max_ppe_failures must be >= 1, got {max_ppe_failures!r}")
    _check_positive("max_speed_factor", max_speed_factor)
    if snapshot_every is not None:
        _check_positive("snapshot_every", snapshot_every)
    if checkpoint_every is not None:
        _check_positive("checkpoint_every", checkpoint_every)
        if out_dir is None:
            raise ValueError("checkpoint_every needs an out_dir to write the checkpoints to")
    timestep = timestep or TimeStepRule()
    layers = wall_layers_needed(scene.h, scene.dx, scheme.wall_reach)
    model, state = scene.build(layers)
    result = Result(scene, scheme, model, state, t_end)
    result.volume_start = interior_kernel_sum(state, model)
    snapshot_every = snapshot_every or scene.snapshot_every or t_end / 10.0
    loop = TimeLoop(result, timestep, t_end, snapshot_every,
                    int(max_ppe_failures), checkpoint_every, max_speed_factor)
    result._record(None, None, None)
    result._sample_probes(loop.probe_set)
    result.snapshots.append({k: np.copy(v) for k, v in state.arrays().items()})
    return loop.go(out_dir, progress)


def resume(path, *, t_end=None, out_dir=None, progress=False):
    """Continue a run from a checkpoint written with ``checkpoint_every``.

    ``path`` is a checkpoint file or a run directory (its latest checkpoint is used).
    ``t_end`` may extend the run; ``out_dir`` defaults to the run directory. The result
    is bit for bit the one the uninterrupted run gives (timings aside).
    """
    loop, run_dir = load_checkpoint(path)
    if t_end is not None:
        _check_positive("t_end", t_end)
        if t_end <= loop.result.state.t:
            raise ValueError(f"t_end = {t_end:g} s is not after the checkpoint's time "
                             f"{loop.result.state.t:g} s")
        loop.t_end = t_end
        loop.result.t_end_requested = t_end
    return loop.go(out_dir or run_dir, progress)


def time_step(state, model, rule):
    """The step ``rule`` (a TimeStepRule) gives for ``state``: U is the largest of the fluid
    speed, the scene's velocity scale and eq. (9)'s pressure velocity sqrt(max|p| / rho)."""
    f = state.is_fluid
    umax = max(float(np.max(np.hypot(state.ux[f], state.uy[f]))), model.velocity_scale,
               math.sqrt(float(np.max(np.abs(state.p[f]))) / model.rho))
    return rule(model.sigma, umax, model.nu, model.g_abs)


def _check_positive(name, value):
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")


class TimeLoop:
    """The time loop and everything it needs to continue later (a checkpoint pickles it)."""

    def __init__(self, result, timestep, t_end, snapshot_every, max_ppe_failures,
                 checkpoint_every, max_speed_factor):
        self.result = result
        self.timestep = timestep
        self.t_end = t_end
        self.snapshot_every = snapshot_every
        self.next_snap = snapshot_every
        self.max_ppe_failures = max_ppe_failures
        self.failures = 0
        self.checkpoint_every = checkpoint_every
        self.next_checkpoint = checkpoint_every
        m = result.model
        self.speed_limit = max_speed_factor * max(m.velocity_scale,
                                                  math.sqrt(m.pressure_scale / m.rho))
        self.probe_set = ProbeSet(*result.scene.probe_locations())
        self.workspace = {}      # carried from step to step by advance() (speed only)

    def _dt(self):
        state = self.result.state
        dt = time_step(state, self.result.model, self.timestep)
        # end exactly at t_end without a sliver of a last step: the pressure that removes
        # the residual divergence scales as rho / dt, so a step of 0.05 dt ends the run
        # with a 20x pressure error (hydrostatic res 32: error 0.09 instead of
        # 0.015 at t = 1). Less than two steps left: two equal ones.
        left = self.t_end - state.t
        if left <= dt:
            return left
        if left < 2.0 * dt:
            return 0.5 * left
        return dt

    def go(self, out_dir, progress):
        result = self.result
        bar = _progress_bar(self.t_end, result.state.t) if progress else None
        self._compile_now = 0.0
        t0 = time.perf_counter()
        good = result.state.copy()
        try:
            while result.state.t < self.t_end * (1 - 1e-12):
                self._one_step(t0)
                good = result.state.copy()
                if bar is not None:
                    bar.update(result.history[-1].dt)
                if (self.checkpoint_every is not None
                        and result.state.t >= self.next_checkpoint * (1 - 1e-9)):
                    self.next_checkpoint += self.checkpoint_every
                    if result.state.t < self.t_end * (1 - 1e-12):
                        write_checkpoint(self, out_dir)
        except KeyboardInterrupt:
            result.state = good
            result.interrupted = True
            where = f"; outputs in {os.path.abspath(out_dir)}" if out_dir is not None else ""
            warnings.warn(f"run interrupted at t = {good.t:.4g} s after {len(result.history)} "
                          f"steps; the result holds what was computed so far{where}",
                          stacklevel=3)
        except SimulationError as exc:
            hint = result.scene.failure_hint(str(exc))
            if hint:
                exc.args = (f"{exc}; {hint}",)
            result.state = good
            result.failure = str(exc)
            result.failure_step, result.failure_t = exc.step, exc.t
            exc.result = result      # what was computed up to the failure, for the caller
            if not result.snapshots or result.snapshots[-1]["step"] != good.step:
                result.snapshots.append({k: np.copy(v) for k, v in good.arrays().items()})
            result.wall_seconds += time.perf_counter() - t0 - self._compile_now
            result.volume_end = interior_kernel_sum(good, result.model)
            if out_dir is not None:
                write_run(result, out_dir)
                exc.last_good_snapshot = os.path.join(result.out_dir, "snapshots",
                                                      f"{good.step:06d}.npz")
            raise
        finally:
            if bar is not None:
                bar.close()
        result.wall_seconds += time.perf_counter() - t0 - self._compile_now
        result.volume_end = interior_kernel_sum(result.state, result.model)
        if out_dir is not None:
            write_run(result, out_dir)
        return result

    def _one_step(self, t0):
        result = self.result
        state, model = result.state, result.model
        dt = self._dt()
        step_start = time.perf_counter()
        rec, ctx_pairs, level = advance(state, model, result.scheme, dt, result.phase_seconds,
                                     self.workspace)
        result.scene_corrections += result.scene.after_step(state)
        if len(result.history) == 0:
            result.phase_seconds.clear()     # the compile step counts in neither
            # the first step pays numba's compilation (from cache: loading)
            result.compile_seconds = time.perf_counter() - step_start
            self._compile_now = result.compile_seconds
        if not rec.ppe_converged:
            self.failures += 1
            warnings.warn(
                f"pressure solve did not converge at step {rec.step} (t = {rec.t:.4g} s): "
                f"{rec.ppe_iterations} iterations, relative residual {rec.ppe_residual:.2e}",
                RuntimeWarning, stacklevel=4)
        _check_state(state, model, rec, self.speed_limit)
        if self.failures >= self.max_ppe_failures:
            raise PressureSolveFailed(
                f"the pressure solve failed {self.failures} times (limit max_ppe_failures = "
                f"{self.max_ppe_failures}); try a smaller time step (TimeStepRule(cfl=...), "
                f"--cfl), another "
                f"preconditioner or a larger maxiter", rec.step, rec.t)
        result._record(rec, ctx_pairs, level)
        result._sample_probes(self.probe_set)
        if state.t >= self.next_snap * (1 - 1e-9) or state.t >= self.t_end * (1 - 1e-12):
            result.snapshots.append({k: np.copy(v) for k, v in state.arrays().items()})
            self.next_snap += self.snapshot_every


def _check_state(state, model, rec, speed_limit=math.inf):
    f = state.is_fluid
    if not np.all(np.isfinite(state.p)):
        raise SimulationError("pressure became NaN or infinite", rec.step, rec.t)
    if not (np.all(np.isfinite(state.ux[f])) and np.all(np.isfinite(state.uy[f]))):
        raise SimulationError("velocity became NaN or infinite", rec.step, rec.t)
    speed = float(np.max(np.hypot(state.ux[f], state.uy[f]))) if f.any() else 0.0
    if speed > speed_limit:
        raise SimulationError(f"the fluid speed ran away: max |u| = {speed:.3g} m/s, above the "
                              f"bound {speed_limit:.3g} m/s (max_speed_factor times the "
                              f"scene's velocity scale); try a smaller CFL number or a fixed step "
                              f"(TimeStepRule(cfl=...) or TimeStepRule(dt=...); --cfl or --dt)",
                              rec.step,
                              rec.t)
    x0, x1, y0, y1 = model.domain
    out = f & ((state.x < x0) | (state.x > x1) | (state.y < y0) | (state.y > y1))
    if out.any():
        raise SimulationError(f"{int(out.sum())} particle(s) left the domain "
                              f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]", rec.step, rec.t)


def _progress_bar(t_end, t_start=0.0):
    from tqdm.auto import tqdm
    return tqdm(total=t_end, initial=t_start, unit="s", delay=2.0, mininterval=0.5,
                bar_format="{l_bar}{bar}| t = {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")
