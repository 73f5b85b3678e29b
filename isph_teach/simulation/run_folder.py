"""The output-folder policy: a run never writes into a folder that holds another run's
results unless told to, and every file of a run folder belongs to one run.

* A run gets a random ``run_id``; its folder holds ``run.json`` (run id, scene, scheme,
  start time) from the first moment, and every checkpoint carries the id in its name and
  its contents, so ``resume`` reads only checkpoints of the run in that folder.
* :func:`prepare_run_folder` checks the folder *before* any computation: a path that is a
  file, lies under a file, is empty or cannot be written to is an error, and so is a folder
  holding the results of another run (``overwrite`` clears it first).
* :func:`default_run_folder` makes a name that no earlier run has used.
"""
import datetime
import json
import os
import shutil
import uuid

RUN_FILE = "run.json"
RUN_ENTRIES = (RUN_FILE, "summary.json", "parameters.json", "history.csv", "probes.csv",
               "snapshots", "checkpoints")


def new_run_id():
    return uuid.uuid4().hex[:12]


def check_out_dir(out_dir, where="run()", name="out_dir"):
    """The folder path as a string, or TypeError/ValueError naming ``where`` and ``name``."""
    if isinstance(out_dir, bytes) or not isinstance(out_dir, (str, os.PathLike)):
        raise TypeError(f"{where}: {name} must be a folder path (a str or a pathlib.Path), "
                        f"got {out_dir!r}")
    path = os.fspath(out_dir)
    if not path.strip():
        raise ValueError(f"{where}: {name} is empty; give a folder, e.g. runs/my-run")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{where}: {name} {path!r} is a file, not a folder")
    up = os.path.dirname(os.path.abspath(path))
    while up and not os.path.exists(up):
        up = os.path.dirname(up)
    if up and not os.path.isdir(up):
        raise ValueError(f"{where}: {name} {path!r} lies under {up!r}, which is a file")
    return os.path.abspath(path)


def holds_run(path):
    return os.path.isdir(path) and any(os.path.exists(os.path.join(path, e))
                                       for e in RUN_ENTRIES)


def read_run_id(path):
    """The run id of the folder's run.json (None when there is none or it is unreadable)."""
    try:
        with open(os.path.join(path, RUN_FILE)) as fh:
            return json.load(fh).get("run_id")
    except (OSError, ValueError, AttributeError):
        return None


def check_run_folder(out_dir, run_id=None, overwrite=False, where="run()", name="out_dir",
                     flag="overwrite=True"):
    """Check ``out_dir`` before any computation; return its absolute path.

    A path that is a file, lies under a file, is empty or cannot be written to is an error
    (the folder is created to find out), and so is a folder holding another run's results
    (any of run.json, summary.json, snapshots, ... not of run ``run_id``) unless
    ``overwrite``. Errors name ``where`` and ``name``; ``flag`` is how the user asks for
    overwriting in that interface.
    """
    path = check_out_dir(out_dir, where, name)
    if holds_run(path) and (run_id is None or read_run_id(path) != run_id) and not overwrite:
        raise ValueError(f"{where}: {name} {path!r} holds the results of another run; "
                         f"give a new folder, or {flag} to clear it first")
    probe = os.path.join(path, f".write-test-{uuid.uuid4().hex[:8]}")
    try:
        os.makedirs(path, exist_ok=True)
        with open(probe, "w"):
            pass
        os.remove(probe)
    except OSError as exc:
        raise ValueError(f"{where}: cannot write to {name} {path!r}: "
                         f"{exc.strerror or exc}") from None
    return path


def prepare_run_folder(out_dir, run_id, info, overwrite=False, where="run()", name="out_dir",
                       flag="overwrite=True"):
    """:func:`check_run_folder`, then clear another run's files (with ``overwrite``) and
    write the folder's run.json (``info``: what it records besides the id)."""
    path = check_run_folder(out_dir, run_id, overwrite, where, name, flag)
    if holds_run(path) and read_run_id(path) != run_id:
        for entry in os.listdir(path):
            full = os.path.join(path, entry)
            shutil.rmtree(full) if os.path.isdir(full) and not os.path.islink(full) \
                else os.remove(full)
    record = {"run_id": run_id, **info,
              "started": datetime.datetime.now().isoformat(timespec="seconds")}
    try:
        write_json_atomic(os.path.join(path, RUN_FILE), record)
    except OSError as exc:
        raise ValueError(f"{where}: cannot write to {name} {path!r}: "
                         f"{exc.strerror or exc}") from None
    return path


def default_run_folder(scene, scheme, resolution, root="runs"):
    """runs/SCENE-SCHEME-RES-YYYYMMDD-HHMMSS (with -2, -3, ... if taken): never reused."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = os.path.join(root, f"{scene}-{scheme}-{resolution:g}-{stamp}")
    path, k = base, 1
    while os.path.exists(path):
        k += 1
        path = f"{base}-{k}"
    return path


def replace_atomic(path, write):
    """Write a file through ``write(tmp_path)`` into ``path.part`` and rename it into place:
    ``path`` is either its old complete self or the new complete file, never a mix."""
    tmp = path + ".part"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_json_atomic(path, data):
    def write(tmp):
        with open(tmp, "w") as fh:
            json.dump(data, fh, indent=2)
    replace_atomic(path, write)
