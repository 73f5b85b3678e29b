"""Running a scene under a scheme: the time loop, its records and the result object.

>>> from isph_teach import run
>>> result = run("hydrostatic", "delta-isph", resolution=16, t_end=0.5)  # doctest: +SKIP
>>> result.summary()["pressure_noise"]                                    # doctest: +SKIP
"""
import math
import time
import warnings
from dataclasses import asdict

import numpy as np

from .diagnostics import interior_kernel_sum, kinetic_energy, pressure_noise
from .errors import PressureSolveFailed, SimulationError
from .probes import ProbeSet
from .scenes import make_scene
from .scenes.base import Scene
from .schemes import SchemeConfig, advance
from .timestep import TimeStepRule
from .walls import wall_layers_needed


class Result:
    """Everything a run computed, in memory: final particles, per-step history, probe
    series, scene series and snapshots. ``summary()`` gives the numbers of summary.json."""

    def __init__(self, scene, scheme, model, state, t_end):
        self.scene, self.scheme, self.model = scene, scheme, model
        self.state = state
        self.t_end_requested = t_end
        self.history = []          # StepRecord per step
        self.diagnostics = {"t": [], "kinetic_energy": [], "pressure_noise": [],
                            "max_speed": []}
        self.series = {"t": []}    # scene series (front, semi-axes, ...)
        self.probes = {"t": []}
        self.snapshots = []        # list of dicts of arrays
        self.wall_seconds = 0.0
        self.compile_seconds = 0.0
        self.interrupted = False
        self.failure = None
        self.volume_start = None
        self.volume_end = None
        self.out_dir = None

    # ---- per-step bookkeeping -------------------------------------------------------
    def _record(self, rec, pairs, level):
        s, m = self.state, self.model
        if rec is not None:
            self.history.append(rec)
        self.diagnostics["t"].append(s.t)
        self.diagnostics["kinetic_energy"].append(kinetic_energy(s, m.rho))
        f = s.is_fluid
        self.diagnostics["max_speed"].append(float(np.max(np.hypot(s.ux[f], s.uy[f]))))
        noise = pressure_noise(s, pairs, m, level > 0) if pairs is not None else 0.0
        self.diagnostics["pressure_noise"].append(noise)
        self.series["t"].append(s.t)
        for k, v in self.scene.step_series(s, m).items():
            self.series.setdefault(k, []).append(v)

    def _sample_probes(self, probe_set):
        if not probe_set.names:
            return
        self.probes["t"].append(self.state.t)
        for k, v in probe_set.sample(self.state, self.model).items():
            self.probes.setdefault(k, []).append(v)

    # ---- results --------------------------------------------------------------------
    def history_arrays(self):
        """Per-step arrays: step, t, dt, ppe_iterations, ppe_residual, ppe_converged, ..."""
        keys = ("step", "t", "dt", "ppe_iterations", "ppe_residual", "ppe_converged",
                "n_surface", "max_divergence")
        return {k: np.array([getattr(r, k) for r in self.history]) for k in keys}

    def summary(self):
        h = self.history_arrays()
        s = self.state
        iters = h["ppe_iterations"]
        out = {
            "scene": self.scene.name,
            "scheme": self.scheme.name,
            "delta": self.scheme.delta,
            "alpha": self.scheme.alpha,
            "shifting": self.scheme.shifting,
            "resolution": self.scene.resolution,
            "n_fluid": s.n_fluid,
            "n_wall": s.n - s.n_fluid,
            "steps": len(self.history),
            "t_end": s.t,
            "dt_mean": float(np.mean(h["dt"])) if len(h["dt"]) else 0.0,
            "wall_seconds": self.wall_seconds,
            "compile_seconds": self.compile_seconds,
            "us_per_particle_step": (1e6 * self.wall_seconds / max(len(self.history), 1)
                                     / max(s.n_fluid, 1)),
            "ppe_method": self.history[-1].ppe_method if self.history else None,
            "ppe_rtol": self.scheme.solver.rtol,
            "ppe_iterations_mean": float(np.mean(iters)) if len(iters) else 0.0,
            "ppe_iterations_max": int(np.max(iters)) if len(iters) else 0,
            "ppe_failures": int(np.sum(~h["ppe_converged"].astype(bool))) if len(iters) else 0,
            "pressure_noise": self.diagnostics["pressure_noise"][-1],
            "pressure_noise_mean": float(np.mean(self.diagnostics["pressure_noise"][1:]))
            if len(self.diagnostics["pressure_noise"]) > 1 else 0.0,
            "volume_change": (self.volume_start / self.volume_end - 1.0)
            if self.volume_end else 0.0,
            "max_divergence": float(np.max(h["max_divergence"])) if len(iters) else 0.0,
            "kinetic_energy": self.diagnostics["kinetic_energy"][-1],
            "status": "failed" if self.failure else ("interrupted" if self.interrupted
                                                      else "completed"),
        }
        if self.failure:
            out["error"] = self.failure
            # the scene's numbers over what was computed before the failure, if they exist
            try:
                out.update(self.scene.metrics(self))
            except Exception:  # noqa: BLE001 - a failed state may not support them
                pass
        else:
            out.update(self.scene.metrics(self))
        return out

    def __repr__(self):
        return (f"<Result {self.scene.name} / {self.scheme.describe()}: {len(self.history)} "
                f"steps to t = {self.state.t:.4g} s, {self.state.n_fluid} fluid particles>")


def run(scene, scheme="delta-isph", *, resolution=None, t_end=1.0, timestep=None,
        snapshot_every=None, out_dir=None, progress=False, max_ppe_failures=5,
        params=None, **scheme_options):
    """Run ``scene`` (a Scene or a scene name) under ``scheme`` (a SchemeConfig or a name).

    Parameters
    ----------
    resolution : particles per the scene's reference length (needed with a scene name).
    t_end : simulated time [s].
    timestep : TimeStepRule (default: the rule with its default constants).
    snapshot_every : simulated seconds between snapshots (default: the scene's
        ``snapshot_every`` attribute if it has one, else t_end / 10).
    out_dir : if given, summary.json, probes.csv, snapshots and parameters are written there.
    progress : show a progress bar (tqdm) when the run lasts more than two seconds.
    max_ppe_failures : raise PressureSolveFailed after this many unconverged solves.
    params : dict of scene parameters (with a scene name).
    scheme_options : delta=, alpha=, shifting=, solver=SolverSettings(...), ...

    Returns a :class:`Result`. A KeyboardInterrupt ends the run early: the result keeps
    what was computed (``result.interrupted`` is True) and outputs are still written.
    """
    if not isinstance(scene, Scene):
        if resolution is None:
            raise ValueError("give a resolution with a scene name, e.g. resolution=24")
        scene = make_scene(scene, resolution, **(params or {}))
    if not isinstance(scheme, SchemeConfig):
        scheme = SchemeConfig(name=scheme, **scheme_options)
    elif scheme_options:
        raise ValueError("give scheme options either in SchemeConfig or as keywords, not both")
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a positive number of seconds, got {t_end!r}")
    if int(max_ppe_failures) < 1:
        raise ValueError(f"max_ppe_failures must be >= 1, got {max_ppe_failures!r}")
    timestep = timestep or TimeStepRule()
    layers = wall_layers_needed(scene.h, scene.dx, scheme.wall_reach)
    model, state = scene.build(layers)
    result = Result(scene, scheme, model, state, t_end)
    probe_set = ProbeSet(*scene.probes())
    # optional scene hook after each step (e.g. a wall-penetration safeguard)
    after_step = getattr(scene, "after_step", None)
    snapshot_every = snapshot_every or getattr(scene, "snapshot_every", None) or t_end / 10.0
    result.volume_start = interior_kernel_sum(state, model)
    result._record(None, None, None)
    result._sample_probes(probe_set)
    result.snapshots.append({k: np.copy(v) for k, v in state.arrays().items()})
    next_snap = snapshot_every
    bar = _progress_bar(t_end) if progress else None
    failures = 0
    t0 = time.perf_counter()
    try:
        while state.t < t_end * (1 - 1e-12):
            f = state.is_fluid
            # eq. (9)'s pressure velocity sqrt(|p| / rho) counts as a velocity scale too
            umax = max(float(np.max(np.hypot(state.ux[f], state.uy[f]))), model.velocity_scale,
                       math.sqrt(float(np.max(np.abs(state.p[f]))) / model.rho))
            dt = timestep(model.sigma, umax, model.nu, model.g_abs)
            dt = min(dt, t_end - state.t) if t_end - state.t > 1e-3 * dt else dt
            step_start = time.perf_counter()
            rec, ctx_pairs, level = advance(state, model, scheme, dt)
            if after_step is not None:
                after_step(state)
            if len(result.history) == 0:
                # the first step pays numba's compilation (from cache: loading)
                result.compile_seconds = time.perf_counter() - step_start
            if not rec.ppe_converged:
                failures += 1
                warnings.warn(
                    f"pressure solve did not converge at step {rec.step} (t = {rec.t:.4g} s): "
                    f"{rec.ppe_iterations} iterations, relative residual {rec.ppe_residual:.2e}",
                    RuntimeWarning, stacklevel=2)
            _check_state(state, model, rec)
            result._record(rec, ctx_pairs, level)
            result._sample_probes(probe_set)
            if failures >= max_ppe_failures:
                raise PressureSolveFailed(
                    f"the pressure solve failed {failures} times (limit max_ppe_failures = "
                    f"{max_ppe_failures}); try a smaller time step (--cfl), another "
                    f"preconditioner or a larger maxiter", rec.step, rec.t)
            if state.t >= next_snap * (1 - 1e-9) or state.t >= t_end * (1 - 1e-12):
                result.snapshots.append({k: np.copy(v) for k, v in state.arrays().items()})
                next_snap += snapshot_every
            if bar is not None:
                bar.update(dt)
    except KeyboardInterrupt:
        result.interrupted = True
        warnings.warn(f"run interrupted at t = {state.t:.4g} s after {len(result.history)} "
                      "steps; the result holds what was computed so far", stacklevel=2)
    except SimulationError as exc:
        result.failure = str(exc)
        exc.result = result      # what was computed up to the failure, for the caller
        result.wall_seconds = time.perf_counter() - t0
        if out_dir is not None:
            from .output import write_run
            write_run(result, out_dir)
        raise
    finally:
        if bar is not None:
            bar.close()
    result.wall_seconds = time.perf_counter() - t0 - result.compile_seconds
    result.volume_end = interior_kernel_sum(state, model)
    if out_dir is not None:
        from .output import write_run
        write_run(result, out_dir)
    return result


def _check_state(state, model, rec):
    f = state.is_fluid
    if not np.all(np.isfinite(state.p)):
        raise SimulationError("pressure became NaN or infinite", rec.step, rec.t)
    if not (np.all(np.isfinite(state.ux[f])) and np.all(np.isfinite(state.uy[f]))):
        raise SimulationError("velocity became NaN or infinite", rec.step, rec.t)
    x0, x1, y0, y1 = model.domain
    out = f & ((state.x < x0) | (state.x > x1) | (state.y < y0) | (state.y > y1))
    if out.any():
        raise SimulationError(f"{int(out.sum())} particle(s) left the domain "
                              f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]", rec.step, rec.t)


def _progress_bar(t_end):
    from tqdm.auto import tqdm
    return tqdm(total=t_end, unit="s", delay=2.0, mininterval=0.5,
                bar_format="{l_bar}{bar}| t = {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")
