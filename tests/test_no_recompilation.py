"""Stable types: a second run (another resolution, another time) compiles nothing new."""
import importlib
import pkgutil

from numba.core.registry import CPUDispatcher

import isph_teach
from isph_teach import run


def _signatures():
    out = {}
    for mod in pkgutil.walk_packages(isph_teach.__path__, "isph_teach."):
        if mod.name.startswith("isph_teach.bench") or mod.name.endswith("__main__"):
            continue
        m = importlib.import_module(mod.name)
        for name, obj in vars(m).items():
            if isinstance(obj, CPUDispatcher):
                out[f"{mod.name}.{name}"] = len(obj.signatures)
    return out


def test_a_second_run_compiles_nothing():
    for scheme in ("isph", "delta-isph", "brookshaw-isph"):
        run("dambreak", scheme, resolution=8, t_end=0.01)
    before = _signatures()
    assert sum(before.values()) > 10
    for scheme in ("isph", "delta-isph", "brookshaw-isph"):
        run("dambreak", scheme, resolution=10, t_end=0.02)
    after = _signatures()
    grew = {k: (before.get(k, 0), v) for k, v in after.items() if v != before.get(k, 0)}
    assert not grew, f"recompiled for new types: {grew}"


def test_every_kernel_of_a_run_can_be_cached():
    """A kernel that reads a ctypes global (e.g. ``numba.get_num_threads()`` or
    ``set_parallel_chunksize`` called inside it) cannot be cached: every new Python session
    would compile it again (seconds at start-up). numba warns about each."""
    import subprocess
    import sys
    code = ("from isph_teach import run\n"
            "for s in ('isph', 'delta-isph', 'brookshaw-isph'):\n"
            "    run('dambreak', s, resolution=8, t_end=0.005)\n"
            "run('taylor-green', 'delta-isph', resolution=10, t_end=0.005)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "Cannot cache" not in p.stderr, p.stderr[-2000:]
