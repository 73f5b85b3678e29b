"""Writing a run directory: summary.json, parameters.json, history.csv, probes.csv,
snapshots/NNNNNN.npz (positions, velocities, pressure, particle kind) and, for a scene that
declares ``figures`` (a ``"module:function"``, see :class:`isph_teach.scenes.base.Scene`),
its figures (a figure that fails only warns)."""
import csv
import importlib
import os
import platform
import warnings
from dataclasses import asdict

import numpy as np

from .run_folder import replace_atomic, write_json_atomic


def _clean(v):
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if np.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def write_run(result, out_dir):
    """Write the run folder. summary.json goes last and its presence means the other files
    are complete: an old summary is removed first, and every file is written through a
    ``.part`` file and renamed into place."""
    os.makedirs(out_dir, exist_ok=True)
    result.out_dir = os.path.abspath(out_dir)
    summary_path = os.path.join(out_dir, "summary.json")
    if os.path.exists(summary_path):
        os.remove(summary_path)          # the folder is incomplete until the new one lands
    summary = _clean(result.summary())
    params = {
        "scene": result.scene.resolved_parameters(),
        "scheme": _clean({"name": result.scheme.name, **asdict(result.scheme)}),
        "model": {k: _clean(getattr(result.model, k)) for k in
                  ("dx", "h", "sigma", "rho", "nu", "g", "periodic", "has_walls",
                   "velocity_scale", "pressure_scale")},
        "python": platform.python_version(),
        "run_id": result.run_id,
    }
    write_json_atomic(os.path.join(out_dir, "parameters.json"), _clean(params))
    h = result.history_arrays()

    def history(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            extra = ["pressure_noise", "kinetic_energy", "max_speed", "min_fluid_distance"]
            w.writerow(list(h) + extra)
            for i in range(len(result.history)):
                w.writerow([h[k][i] for k in h] + [result.diagnostics[k][i + 1] for k in extra])
    replace_atomic(os.path.join(out_dir, "history.csv"), history)
    if len(result.probes) > 1:
        def probes(tmp):
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                names = list(result.probes)
                w.writerow(names)
                for row in zip(*(result.probes[k] for k in names)):
                    w.writerow([f"{v:.9g}" for v in row])
        replace_atomic(os.path.join(out_dir, "probes.csv"), probes)
    snap_dir = os.path.join(out_dir, "snapshots")
    os.makedirs(snap_dir, exist_ok=True)
    for snap in result.snapshots:
        path = os.path.join(snap_dir, f"{int(snap['step']):06d}.npz")

        def write(tmp, snap=snap):
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **snap)
        replace_atomic(path, write)
    if result.scene.figures is not None:
        try:
            figure_function(result.scene.figures)(result, out_dir)
        except Exception as exc:  # noqa: BLE001 - figures must not lose the run's data
            warnings.warn(f"figures of {result.scene.name} not written: {exc}", stacklevel=2)
    write_json_atomic(summary_path, summary)
    return result.out_dir


def figure_function(spec):
    """The function named by a scene's ``figures`` declaration, ``"package.module:function"``
    (imported only now, so that running a scene never loads matplotlib)."""
    module, _, name = spec.partition(":")
    if not module or not name:
        raise ValueError(f"a scene's figures must be 'module:function', got {spec!r}")
    return getattr(importlib.import_module(module), name)
