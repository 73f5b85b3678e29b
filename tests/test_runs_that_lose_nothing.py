"""Checkpoint/resume bit for bit, failures that stop cleanly, interrupts that keep their data."""
import glob
import json
import math
import os

import numpy as np
import pytest

from isph_teach import resume, run
from isph_teach.cli import main
from isph_teach.simulation.errors import SimulationError

TIMINGS = {"wall_seconds", "compile_seconds", "us_per_particle_step"}


def _numbers(summary):
    return {k: v for k, v in summary.items()
            if k not in TIMINGS and not k.startswith("seconds_")}


def _final_snapshot(run_dir):
    last = sorted(glob.glob(os.path.join(run_dir, "snapshots", "*.npz")))[-1]
    return dict(np.load(last))


@pytest.mark.parametrize("scheme", ["delta-isph", "brookshaw-isph"])
def test_resume_equals_uninterrupted_bit_for_bit(tmp_path, scheme):
    full = run("hydrostatic", scheme, resolution=10, t_end=0.3, out_dir=tmp_path / "a",
               checkpoint_every=0.1)
    first = sorted(glob.glob(str(tmp_path / "a" / "checkpoints" / "*.pkl")))[0]
    again = resume(first, out_dir=tmp_path / "b")
    assert 0 < int(os.path.basename(first)[:6]) < len(full.history)
    for key in ("x", "y", "ux", "uy", "p"):
        assert np.array_equal(getattr(full.state, key), getattr(again.state, key)), key
    assert _numbers(full.summary()) == _numbers(again.summary())
    assert [r.ppe_iterations for r in full.history] == [r.ppe_iterations for r in again.history]


def test_cli_resume_from_a_run_directory(tmp_path, capsys):
    a, b = str(tmp_path / "a"), str(tmp_path / "b")
    assert main(["run", "hydrostatic", "--scheme", "delta-isph", "--resolution", "10",
                 "--t-end", "0.3", "--checkpoint-every", "0.1", "--out", a, "--quiet"]) == 0
    for extra in sorted(glob.glob(os.path.join(a, "checkpoints", "*.pkl")))[1:]:
        os.remove(extra)          # as if the run had stopped after its first checkpoint
    assert main(["resume", a, "--out", b, "--quiet"]) == 0
    sa = json.load(open(os.path.join(a, "summary.json")))
    sb = json.load(open(os.path.join(b, "summary.json")))
    assert _numbers(sa) == _numbers(sb)
    fa, fb = _final_snapshot(a), _final_snapshot(b)
    assert all(np.array_equal(fa[k], fb[k]) for k in ("x", "y", "ux", "uy", "p"))
    assert main(["resume", str(tmp_path / "nothing-here"), "--quiet"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_unstable_settings_stop_with_a_clear_message_and_the_last_good_state(tmp_path, capsys):
    out = str(tmp_path / "boom")
    code = main(["run", "hydrostatic", "--scheme", "delta-isph", "--resolution", "24",
                 "--t-end", "3", "--delta", "1", "--cfl", "2", "--out", out, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1
    assert "run failed" in err[0] and "at step" in err[0] and "last good state" in err[0]
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert summary["status"] == "failed" and summary["error"]
    assert summary["last_good_step"] == summary["failure_step"] - 1

    def finite(v):
        if isinstance(v, dict):
            return all(finite(x) for x in v.values())
        if isinstance(v, list):
            return all(finite(x) for x in v)
        return v is not None and (not isinstance(v, float) or math.isfinite(v))
    assert finite({k: v for k, v in summary.items() if k != "shifting_coefficient"
                   and k != "shifting_correct_velocity"})
    snap = _final_snapshot(out)
    assert int(snap["step"]) == summary["last_good_step"]
    assert all(np.all(np.isfinite(snap[k])) for k in ("x", "y", "ux", "uy", "p"))


def test_a_runaway_speed_is_a_failure(monkeypatch):
    with pytest.raises(SimulationError, match="speed ran away"):
        run("hydrostatic", "delta-isph", resolution=8, t_end=0.5, max_speed_factor=1e-6)


def test_interrupt_writes_what_it_has_and_says_where(tmp_path, monkeypatch):
    import isph_teach.simulation.loop as sim
    real, calls = sim.advance, {"n": 0}

    def interrupted_midway(state, *a, **k):
        calls["n"] += 1
        if calls["n"] == 5:
            state.x[:] = np.nan     # a half-done step must not leak into the result
            raise KeyboardInterrupt
        return real(state, *a, **k)
    monkeypatch.setattr(sim, "advance", interrupted_midway)
    with pytest.warns(UserWarning, match=str(tmp_path)):
        r = run("hydrostatic", "delta-isph", resolution=8, t_end=1.0, out_dir=tmp_path)
    assert r.interrupted and len(r.history) == 4 and r.state.step == 4
    assert np.all(np.isfinite(r.state.x))
    s = json.load(open(tmp_path / "summary.json"))
    assert s["status"] == "interrupted" and s["steps"] == 4


@pytest.mark.parametrize("bad", [dict(t_end=0), dict(t_end=float("nan")),
                                 dict(checkpoint_every=0.1), dict(max_speed_factor=-1),
                                 dict(snapshot_every=0)])
def test_run_options_are_checked(bad):
    kw = dict(resolution=8, t_end=0.1)
    kw.update(bad)
    with pytest.raises(ValueError, match=next(iter(bad))):
        run("hydrostatic", "delta-isph", **kw)
