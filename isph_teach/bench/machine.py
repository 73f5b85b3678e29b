"""What machine and code a benchmark ran on (written beside every result)."""
import os
import platform
import subprocess


def cpu_model(cpuinfo="/proc/cpuinfo"):
    """The processor's name with its family and model numbers, e.g. "AMD EPYC (family 26,
    model 2)", from the first processor's block of ``cpuinfo``. A virtual machine often
    names only the brand ("AMD EPYC"); the numbers still tell one processor generation from
    another. Without them (e.g. on ARM), the name alone."""
    fields = {}
    try:
        with open(cpuinfo) as fh:
            for line in fh:
                if not line.strip():
                    break                  # the first processor's block is enough
                key, _, value = line.partition(":")
                fields[key.strip()] = value.strip()
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or "unknown"
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name


def git_commit():
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                                text=True, check=True).stdout.strip()
        # "dirty" when the package's own sources differ from the commit
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                os.path.dirname(here)], cwd=here, capture_output=True,
                               text=True).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _threading_layer():
    """The layer numba's parallel loops run on (it is chosen at the first parallel loop)."""
    import numba
    import numpy as np
    from ..sph.neighbours import find_pairs
    find_pairs(np.zeros(2), np.array([0.0, 1.0]), 1.0)     # runs a parallel loop
    try:
        return numba.threading_layer()
    except ValueError:
        return "none"


def describe(run_threads=None):
    """The machine, the software and the commit, for a suite's ``machine.json`` and CSV
    headers. ``numba_threads`` is the number of threads each run used: ``run_threads`` when
    the runs are not in this process (:func:`isph_teach.bench.sweep.sweep`'s workers have
    one, ``RUN_THREADS``), else this process's setting."""
    import numba
    import numpy
    import scipy
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "numba_threads": int(run_threads) if run_threads is not None
        else numba.config.NUMBA_NUM_THREADS,
        "threading_layer": _threading_layer(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "commit": git_commit(),
    }
