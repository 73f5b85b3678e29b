"""Checkpoints: a complete, restartable state of a run, and reading it back.

A checkpoint is the pickled :class:`~isph_teach.simulation.loop.TimeLoop` — the particles, the
scene, the scheme, the time-step rule, everything recorded so far and the loop's own
counters — so :func:`isph_teach.resume` continues bit for bit where the run stopped.
Files: ``RUN_DIR/checkpoints/NNNNNN.pkl`` (NNNNNN = step). Pickle runs code on loading:
only resume checkpoints you wrote yourself.
"""
import glob
import os
import pickle

FORMAT = 2      # 2: schemes are Scheme objects (1: SchemeConfig, before the layout move)


def write_checkpoint(loop, out_dir):
    folder = os.path.join(out_dir, "checkpoints")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{loop.result.state.step:06d}.pkl")
    tmp = path + ".part"
    with open(tmp, "wb") as fh:
        pickle.dump({"format": FORMAT, "loop": loop}, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)      # a checkpoint file is either complete or absent
    return path


def latest_checkpoint(run_dir):
    files = sorted(glob.glob(os.path.join(run_dir, "checkpoints", "*.pkl")))
    if not files:
        raise FileNotFoundError(
            f"no checkpoint in {run_dir!r} (looked for checkpoints/*.pkl); runs write them "
            f"only with checkpoint_every= (run()) or --checkpoint-every SECONDS")
    return files[-1]


def load_checkpoint(path):
    """Return (TimeLoop, run directory) from a checkpoint file or a run directory."""
    if os.path.isdir(path):
        path = latest_checkpoint(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint {path!r} does not exist")
    with open(path, "rb") as fh:
        data = pickle.load(fh)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path!r} is not an isph_teach checkpoint of format {FORMAT}")
    run_dir = os.path.dirname(os.path.dirname(os.path.abspath(path)))
    return data["loop"], run_dir
