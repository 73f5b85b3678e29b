"""Checkpoints: a complete, restartable state of a run, and reading it back.

A checkpoint is the pickled :class:`~isph_teach.simulation.loop.TimeLoop` -- the particles,
the scene, the scheme, the time-step rule, everything recorded so far and the loop's own
counters -- so :func:`isph_teach.resume` continues bit for bit where the run stopped. It is
gzip-compressed and named ``RUN_DIR/checkpoints/ckpt-RUNID-NNNNNN.pkl.gz`` (RUNID: the run's
id, see :mod:`isph_teach.simulation.run_folder`; NNNNNN: the step). It is written through a
``.part`` file and renamed, so a checkpoint file is either complete or absent; only the
newest ``keep`` of a run are kept. Reading validates each file and falls back, with a
warning, to the newest intact checkpoint of the same run. Pickle runs code on loading: only
resume checkpoints you wrote yourself.
"""
import glob
import gzip
import os
import pickle
import warnings

from .run_folder import read_run_id, replace_atomic

FORMAT = 3   # 3: gzip, run id in name and contents (2: plain pickle; 1: SchemeConfig)
KEEP = 3


class CheckpointError(ValueError):
    """No intact checkpoint of the run could be read."""


def checkpoint_path(run_dir, run_id, step):
    return os.path.join(run_dir, "checkpoints", f"ckpt-{run_id}-{step:06d}.pkl.gz")


def write_checkpoint(loop, out_dir, keep=KEEP):
    """Write the loop's checkpoint into ``out_dir/checkpoints``; keep the newest ``keep``."""
    run_id = loop.result.run_id
    path = checkpoint_path(out_dir, run_id, loop.result.state.step)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    payload = {"format": FORMAT, "run_id": run_id, "step": loop.result.state.step,
               "t": loop.result.state.t, "loop": loop}

    def write(tmp):
        with gzip.open(tmp, "wb", compresslevel=3) as fh:
            pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)
    replace_atomic(path, write)
    for old in run_checkpoints(out_dir, run_id)[:-keep] if keep else []:
        os.remove(old)
    return path


def run_checkpoints(run_dir, run_id):
    """This run's checkpoint files, oldest first."""
    pattern = os.path.join(run_dir, "checkpoints", f"ckpt-{run_id}-*.pkl.gz")
    return sorted(glob.glob(pattern))


def read_checkpoint(path, run_id=None):
    """The TimeLoop of one checkpoint file; CheckpointError naming the file if it is damaged,
    of another format, or of another run than ``run_id``."""
    try:
        with gzip.open(path, "rb") as fh:
            data = pickle.load(fh)
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError,
            IndexError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {path!r} is damaged or incomplete "
                              f"({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path!r} is not an isph_teach checkpoint of format {FORMAT}")
    if run_id is not None and data.get("run_id") != run_id:
        raise CheckpointError(f"checkpoint {path!r} belongs to run {data.get('run_id')!r}, "
                              f"not to this folder's run {run_id!r}")
    return data["loop"]


def load_checkpoint(path):
    """(TimeLoop, run directory) from a checkpoint file or a run directory.

    For a run directory: the newest intact checkpoint of the run named in its run.json
    (older checkpoints of the same run are tried, with a warning, when newer ones are
    damaged; checkpoints of other runs are never read)."""
    if os.path.isfile(path):
        loop = read_checkpoint(path)
        return loop, os.path.dirname(os.path.dirname(os.path.abspath(path)))
    if not os.path.isdir(path):
        raise FileNotFoundError(f"checkpoint {path!r} does not exist")
    run_id = read_run_id(path)
    if run_id is None:
        raise FileNotFoundError(f"{path!r} is not a run folder (no readable run.json)")
    files = run_checkpoints(path, run_id)
    if not files:
        raise FileNotFoundError(
            f"no checkpoint of run {run_id} in {path!r} (looked for checkpoints/ckpt-{run_id}-"
            f"*.pkl.gz); a run writes them with checkpoint_every= (run()) or "
            f"--checkpoint-every SECONDS, and when it is interrupted")
    problems = []
    for f in reversed(files):
        try:
            loop = read_checkpoint(f, run_id)
        except CheckpointError as exc:
            problems.append(str(exc))
            continue
        for p in problems:
            warnings.warn(f"{p}; continuing from the older {os.path.basename(f)}",
                          RuntimeWarning, stacklevel=3)
        return loop, os.path.abspath(path)
    raise CheckpointError("; ".join(problems))
