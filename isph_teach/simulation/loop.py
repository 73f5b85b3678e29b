"""Running a scene under a scheme: the time loop (:class:`TimeLoop`), :func:`run` and
:func:`resume`, and the checks of run()'s arguments.

>>> from isph_teach import run
>>> result = run("hydrostatic", "delta-isph", resolution=16, t_end=0.5)  # doctest: +SKIP
>>> result.summary()["pressure_noise"]                                    # doctest: +SKIP
"""
import math
import os
import time
import warnings

import numpy as np

from ..pressure.volume_correction import FULL_SUPPORT
from ..pressure.wall_rows import wall_layers_needed
from ..scenes import make_scene
from ..scenes.base import Scene
from ..schemes import Scheme, advance, make_scheme
from ..schemes.step import neighbours_and_levels
from ..schemes.timestep import TimeStepRule
from ..solvers.linear import SolverSettings
from .checkpoint import KEEP, load_checkpoint, write_checkpoint
from .diagnostics import interior_kernel_sum
from .errors import PressureSolveFailed, SimulationError
from .output import write_run
from .probes import ProbeSet
from .result import Result
from .run_folder import new_run_id, prepare_run_folder
from .stop_signals import StopRequest


RUN_OPTIONS = ("resolution", "t_end", "timestep", "snapshot_every", "out_dir", "overwrite",
               "progress", "max_ppe_failures", "params", "checkpoint_every", "keep_checkpoints",
               "max_speed_factor")


def run(scene, scheme="delta-isph", *, resolution=None, t_end=1.0, timestep=None,
        snapshot_every=None, out_dir=None, overwrite=False, progress=False,
        max_ppe_failures=5, params=None, checkpoint_every=None, keep_checkpoints=KEEP,
        max_speed_factor=10.0, **scheme_options):
    """Run ``scene`` (a Scene or a scene name) under ``scheme`` (a Scheme or a name).

    Parameters
    ----------
    resolution : particles per the scene's reference length (with a scene name only; a
        Scene object carries its own).
    t_end : simulated time [s].
    timestep : a TimeStepRule (default: the rule with its default constants); for a fixed
        step, ``TimeStepRule(dt=...)``.
    snapshot_every : simulated seconds between snapshots (default: the scene's
        ``snapshot_every``, else t_end / 10).
    out_dir : if given, the run folder (summary.json, parameters.json, history.csv,
        probes.csv, snapshots/, checkpoints/). It is checked before anything is computed; a
        folder holding another run's results is refused unless ``overwrite`` (which clears it
        first).
    progress : show a progress bar (tqdm) when the run lasts more than two seconds.
    max_ppe_failures : raise PressureSolveFailed after this many unconverged solves (an
        integer >= 1).
    params : dict of scene parameters (with a scene name only).
    checkpoint_every : simulated seconds between checkpoints (complete restartable states in
        ``out_dir/checkpoints``; needs ``out_dir``); see :func:`resume`. ``keep_checkpoints``:
        how many of the newest are kept (default 3).
    max_speed_factor : a fluid speed above this many times the scene's velocity scale
        (the larger of its own scale and sqrt(pressure scale / rho)) stops the run.
    scheme_options : the scheme's options (delta=, alpha=, shifting=True/False or "on"/"off",
        solver=SolverSettings(...) or a method name, ...; see
        :class:`isph_teach.schemes.Scheme`).

    Returns a :class:`Result`. Ctrl-C or SIGTERM (a kernel interrupt in a notebook) ends
    the run after the current step: the result holds the exact state it stopped at
    (``result.interrupted`` is True), and with ``out_dir`` the folder gets the outputs, a
    final snapshot and a checkpoint of that state, from which :func:`resume` continues bit
    for bit. A run that goes wrong (NaN, a particle leaving the domain, a runaway speed,
    repeated pressure-solve failures) raises SimulationError at the first bad step; the
    folder then holds the last good state (as its final snapshot) and a summary with
    ``status = "failed"``.
    """
    if isinstance(scene, Scene):
        if resolution is not None or params is not None:
            raise ValueError("run(): a Scene object carries its own resolution and "
                             "parameters; give them to make_scene(name, resolution, "
                             "**params), or pass the scene's name to run()")
    else:
        if not isinstance(scene, str):
            raise TypeError(f"run(): scene must be a scene name or a Scene, got {scene!r}")
        if resolution is None:
            raise ValueError("run(): give a resolution with a scene name, e.g. resolution=24")
        if params is not None and not isinstance(params, dict):
            raise TypeError(f"run(): params must be a dict of scene parameters, e.g. "
                            f"params={{'g': 1.0}}, got {params!r}")
        scene = make_scene(scene, resolution, **(params or {}))
    if isinstance(scheme, Scheme):
        if scheme_options:
            raise ValueError("run(): give scheme options either in the Scheme object or as "
                             "keywords of run(), not both")
    else:
        if not isinstance(scheme, str):
            raise TypeError(f"run(): scheme must be a scheme name or a Scheme, got {scheme!r}")
        scheme = _scheme_from_options(scheme, scheme_options)
    scheme = scheme.resolved(scene)
    _check_positive("t_end", t_end)
    if isinstance(max_ppe_failures, bool) or not isinstance(max_ppe_failures, int) \
            or max_ppe_failures < 1:
        raise ValueError(f"run(): max_ppe_failures must be an integer >= 1, got "
                         f"{max_ppe_failures!r}")
    if isinstance(keep_checkpoints, bool) or not isinstance(keep_checkpoints, int) \
            or keep_checkpoints < 1:
        raise ValueError(f"run(): keep_checkpoints must be an integer >= 1, got "
                         f"{keep_checkpoints!r}")
    _check_positive("max_speed_factor", max_speed_factor)
    if snapshot_every is not None:
        _check_positive("snapshot_every", snapshot_every)
    if timestep is not None and not isinstance(timestep, TimeStepRule):
        hint = (f" (a fixed step: timestep=TimeStepRule(dt={timestep!r}))"
                if isinstance(timestep, (int, float)) and not isinstance(timestep, bool) else "")
        raise TypeError(f"run(): timestep must be a TimeStepRule, got {timestep!r}{hint}")
    if checkpoint_every is not None:
        _check_positive("checkpoint_every", checkpoint_every)
        if out_dir is None:
            raise ValueError("run(): checkpoint_every needs an out_dir to write the "
                             "checkpoints to")
    run_id = new_run_id()
    if out_dir is not None:
        out_dir = prepare_run_folder(out_dir, run_id, {
            "scene": scene.name, "scheme": scheme.name, "resolution": scene.resolution,
            "t_end": t_end}, overwrite=bool(overwrite))
    timestep = timestep or TimeStepRule()
    layers = wall_layers_needed(scene.h, scene.dx, scheme.wall_reach)
    model, state = scene.build(layers)
    result = Result(scene, scheme, model, state, t_end)
    result.run_id = run_id
    result.volume_start = interior_kernel_sum(state, model)
    if scheme.volume_correction > 0:
        model.kernel_sum_reference = interior_kernel_sum(state, model, FULL_SUPPORT)
    snapshot_every = snapshot_every or scene.snapshot_every or t_end / 10.0
    loop = TimeLoop(result, timestep, t_end, snapshot_every, max_ppe_failures,
                    checkpoint_every, max_speed_factor, keep_checkpoints)
    result._record(None, None, None)
    result._sample_probes(loop.probe_set)
    result._snapshot(state)
    return loop.go(out_dir, progress)


def _scheme_from_options(name, options):
    """The scheme ``name`` from run()'s keyword options, with errors that name run()."""
    from ..schemes import scheme_class
    cls = scheme_class(name)
    valid = cls.option_names()
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise ValueError(f"run() got unknown keyword argument(s) {', '.join(unknown)}; "
                         f"run() takes {', '.join(RUN_OPTIONS)} and the options of scheme "
                         f"{name!r}: {', '.join(valid)}")
    options = dict(options)
    solver = options.get("solver")
    if isinstance(solver, str):
        options["solver"] = SolverSettings(method=solver)
    elif solver is not None and not isinstance(solver, SolverSettings):
        raise TypeError(f"run(): solver must be a SolverSettings or a method name such as "
                        f"'bicgstab', got {solver!r}")
    return make_scheme(name, **options)


def resume(path, *, t_end=None, out_dir=None, overwrite=False, progress=False):
    """Continue a run from its newest intact checkpoint.

    ``path`` is a run folder (its newest intact checkpoint of that folder's run is used; a
    damaged newer one is skipped with a warning) or one checkpoint file. ``t_end`` may
    extend the run; ``out_dir`` defaults to the run folder (another folder must not hold
    another run's results unless ``overwrite``). The result is bit for bit the one the
    uninterrupted run gives (timings aside).
    """
    loop, out = prepare_resume(path, t_end, out_dir, overwrite)
    return loop.go(out, progress)


# how resume()'s arguments are named in an interface's errors: run()'s keywords here, the
# command line's flags in isph_teach.cli
RESUME_TERMS = dict(where="resume()", t_end="t_end", out_dir="out_dir", overwrite="overwrite=True")


def prepare_resume(path, t_end=None, out_dir=None, overwrite=False, terms=RESUME_TERMS):
    """(TimeLoop, output folder) of :func:`resume`, checked and ready to ``go``: the
    checkpoint read once, ``t_end`` after its time, ``out_dir`` prepared. Errors name the
    arguments as ``terms`` does (see :data:`RESUME_TERMS`)."""
    loop, run_dir = load_checkpoint(path)
    if t_end is not None:
        _check_positive(terms["t_end"], t_end)
        if t_end <= loop.result.state.t:
            raise ValueError(f"{terms['where']}: {terms['t_end']} = {t_end:g} s is not after "
                             f"the checkpoint's time {loop.result.state.t:g} s")
        loop.t_end = t_end
        loop.result.t_end_requested = t_end
    loop.result.resumes.append([loop.result.state.step, loop.result.state.t])
    if out_dir is None:
        return loop, run_dir
    r = loop.result
    out_dir = prepare_run_folder(out_dir, r.run_id, {
        "scene": r.scene.name, "scheme": r.scheme.name, "resolution": r.scene.resolution,
        "t_end": loop.t_end, "resumed_from": run_dir}, overwrite=bool(overwrite),
        where=terms["where"], name=terms["out_dir"], flag=terms["overwrite"])
    return loop, out_dir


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
                 checkpoint_every, max_speed_factor, keep_checkpoints=KEEP):
        self.result = result
        self.timestep = timestep
        self.t_end = t_end
        self.snapshot_every = snapshot_every
        self.next_snap = snapshot_every
        self.max_ppe_failures = max_ppe_failures
        self.failures = 0
        self.checkpoint_every = checkpoint_every
        self.next_checkpoint = checkpoint_every
        self.keep_checkpoints = keep_checkpoints
        m = result.model
        self.speed_limit = max_speed_factor * m.speed_scale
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

    def _clock_in(self):
        """Add the loop time since the last call to wall_seconds (loading steps excluded)."""
        now = time.perf_counter()
        self.result.wall_seconds += now - self._t0 - self._loading
        self._t0, self._loading = now, 0.0

    def go(self, out_dir, progress):
        result = self.result
        result.interrupted, result.stop_signal = False, None   # a resumed run goes on
        with StopRequest() as stop:
            bar = _progress_bar(self.t_end, result.state.t) if progress else None
            self._t0, self._loading, self._first = time.perf_counter(), 0.0, True
            good = result.state.copy()
            try:
                while result.state.t < self.t_end * (1 - 1e-12) and not stop.requested:
                    self._one_step()
                    good = result.state.copy()
                    if bar is not None:
                        bar.update(result.history[-1].dt)
                    if (self.checkpoint_every is not None
                            and result.state.t >= self.next_checkpoint * (1 - 1e-9)):
                        self.next_checkpoint += self.checkpoint_every
                        if result.state.t < self.t_end * (1 - 1e-12) and not stop.requested:
                            self._clock_in()
                            write_checkpoint(self, out_dir, self.keep_checkpoints)
            except KeyboardInterrupt:
                # only where the signal handlers could not be installed (not the main
                # thread): the step in progress is dropped, with whatever it had recorded
                result.state = good
                result._keep_up_to(good.step)
                result.interrupted = True
                result.stop_signal = "SIGINT"
            except SimulationError as exc:
                if isinstance(exc, PressureSolveFailed):
                    good = result.state.copy()   # that step is finite and recorded
                self._fail(exc, good, out_dir)
                raise
            finally:
                if bar is not None:
                    bar.close()
            if stop.requested:
                result.interrupted = True
                result.stop_signal = stop.name
            self._clock_in()
            result.volume_end = interior_kernel_sum(result.state, result.model)
            if result.interrupted:
                self._keep_stopping_state(out_dir)
            if out_dir is not None:
                write_run(result, out_dir)
        if result.interrupted:
            where = (f"; results and a checkpoint of this state in {result.out_dir}"
                     if out_dir is not None else "")
            warnings.warn(f"run interrupted ({result.stop_signal}) at t = {result.state.t:.4g} "
                          f"s after {len(result.history)} steps; the result holds the state "
                          f"it stopped at{where}", stacklevel=3)
        return result

    def _keep_stopping_state(self, out_dir):
        """A final snapshot and (with a folder) a checkpoint of the exact stopping state."""
        result = self.result
        result._snapshot(result.state)
        if out_dir is not None:
            write_checkpoint(self, out_dir, self.keep_checkpoints)

    def _fail(self, exc, good, out_dir):
        result = self.result
        result.state = good
        result.failure = str(exc)
        result.failure_step, result.failure_t = exc.step, exc.t
        exc.result = result      # what was computed up to the failure, for the caller
        result._snapshot(good)
        self._clock_in()
        result.volume_end = interior_kernel_sum(good, result.model)
        if out_dir is not None:
            write_run(result, out_dir)
            exc.last_good_snapshot = os.path.join(result.out_dir, "snapshots",
                                                  f"{good.step:06d}.npz")

    def _one_step(self):
        result = self.result
        state, model = result.state, result.model
        dt = self._dt()
        step_start = time.perf_counter()
        phases = dict(result.phase_seconds) if self._first else None
        rec, ctx_pairs, level = advance(state, model, result.scheme, dt, result.phase_seconds,
                                        self.workspace)
        result.scene_corrections += result.scene.after_step(state)
        if model.outflow:
            removed = remove_outflow(state, model)
            if removed:
                rec.particles_removed = removed
                self.workspace.clear()     # it holds per-particle arrays (speed only)
                # the step's pairs number the particles before the removal: this step's
                # diagnostics use the pairs at r^{n+1} instead of r*
                ctx_pairs, level = neighbours_and_levels(state, model, result.scheme)
        if self._first:
            # the first step of a run (or of a resumed run) pays numba's compilation or the
            # loading of its cache: it counts in neither the loop time nor the phases
            self._first = False
            result.phase_seconds.clear()
            result.phase_seconds.update(phases)
            took = time.perf_counter() - step_start
            result.compile_seconds += took
            self._loading += took
        else:
            result.timed_steps += 1
        if not rec.ppe_converged:
            self.failures += 1
            warnings.warn(
                f"pressure solve did not converge at step {rec.step} (t = {rec.t:.4g} s): "
                f"{rec.ppe_iterations} iterations, relative residual {rec.ppe_residual:.2e}",
                RuntimeWarning, stacklevel=4)
        _check_state(state, model, rec, self.speed_limit,
                     _runaway_hint(result.scheme, self.timestep))
        result._record(rec, ctx_pairs, level)
        result._sample_probes(self.probe_set)
        if self.failures >= self.max_ppe_failures:
            raise PressureSolveFailed(
                f"the pressure solve failed {self.failures} times (limit max_ppe_failures = "
                f"{self.max_ppe_failures}); try a smaller time step (TimeStepRule(cfl=...), "
                f"--cfl), another preconditioner, a looser rtol or a larger maxiter "
                f"(SolverSettings(...), --preconditioner / --rtol / --maxiter)", rec.step,
                rec.t)
        if state.t >= self.next_snap * (1 - 1e-9) or state.t >= self.t_end * (1 - 1e-12):
            result._snapshot(state)
            self.next_snap += self.snapshot_every


def outside_domain(state, model):
    """The fluid particles outside ``model.domain``."""
    x0, x1, y0, y1 = model.domain
    return state.is_fluid & ((state.x < x0) | (state.x > x1) | (state.y < y0) | (state.y > y1))


def remove_outflow(state, model):
    """Remove the fluid particles outside ``model.domain`` (an outflow domain: the water
    leaves over a wall top); return how many. Where a particle passes the domain's edge is
    not checked: water that went over a wall and is held to its outside by suction crawls
    down it and passes the outer face below the top, or the floor's outer face, like a
    particle that went through the wall would (the open dam break at resolution 32 has both
    kinds of crawler; see :mod:`isph_teach.scenes.dambreak`)."""
    out = outside_domain(state, model)
    n = int(out.sum())
    if n:
        state.keep(~out)
    return n


def _runaway_hint(scheme, timestep):
    """More advice for a runaway where a smaller CFL number may not help: the per-step volume
    correction with the adaptive step (see :mod:`isph_teach.pressure.volume_correction`)."""
    if (scheme.volume_correction > 0 and scheme.volume_correction_form == "per-step"
            and timestep.dt is None):
        return ("; with the per-step volume correction a smaller CFL number can make it worse "
                "(its pressure grows as 1/dt^2 and shortens the next step): try "
                "volume_correction_form='per-time' (--volume-correction-form per-time)")
    return ""


def _check_state(state, model, rec, speed_limit=math.inf, hint=""):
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
                              f"(TimeStepRule(cfl=...) or TimeStepRule(dt=...); --cfl or --dt)"
                              f"{hint}", rec.step, rec.t)
    out = outside_domain(state, model)
    if out.any():
        x0, x1, y0, y1 = model.domain
        raise SimulationError(f"{int(out.sum())} particle(s) left the domain "
                              f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]", rec.step, rec.t)


def _progress_bar(t_end, t_start=0.0):
    from tqdm.auto import tqdm
    return tqdm(total=t_end, initial=t_start, unit="s", delay=2.0, mininterval=0.5,
                bar_format="{l_bar}{bar}| t = {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")
