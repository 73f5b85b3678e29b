"""The peer suite's parts that need no PySPH: fronts, errors, the choice, the clean skip."""
import math

import numpy as np
import pytest

from isph_teach.bench import peer
from isph_teach.bench.__main__ import main as bench_main


def test_front_series_measures_from_the_wall_with_half_a_spacing():
    # fluid's first particle centre at x0 = 0.015 (wall face at 0), dx = 0.03, a = 1
    T, Z = peer.front_series([0.0, 0.7], [0.985, 2.985], x_wall=0.0, dx=0.03)
    assert Z == pytest.approx([1.0, 3.0])
    assert T[1] == pytest.approx(0.7 * math.sqrt(2 * 9.81))
    _, Z2 = peer.front_series([0.0], [1.985], x_wall=1.0, dx=0.03, a=0.5)
    assert Z2[0] == pytest.approx(2.0)


def test_front_errors_zero_on_the_reference_and_grow_with_an_offset():
    from isph_teach.scenes.reference import load_reference

    from conftest import reference_or_skip
    reference_or_skip("martin-moyce-2.25in")
    _, mm = load_reference("martin-moyce-2.25in")
    T, Z = np.r_[0.0, mm[:, 0]], np.r_[1.0, mm[:, 1]]
    rel, dz, _ = peer.front_errors(T, Z)
    assert rel == pytest.approx(0.0, abs=1e-12) and dz == pytest.approx(0.0, abs=1e-12)
    rel2, dz_mm, dz2 = peer.front_errors(T, 1.1 * Z)
    assert rel2 == pytest.approx(0.1, rel=1e-9)
    assert dz_mm == pytest.approx(0.1 * mm[:, 1][mm[:, 0] <= 2.8].max(), rel=1e-9)
    assert dz2 > 0


def test_choose_takes_the_fastest_run_as_accurate_as_the_peer_within_a_spacing():
    # the peer's spacing is 0.03 m in a 1.02 m column: 0.0294 in Z; accuracy is judged
    # against the MPS front, the distance from Martin & Moyce is reported beside
    p = dict(front_vs_martin_moyce_max_abs_dZ=0.2, front_vs_mps_max_abs_dZ=0.1, dx=0.03,
             column_width=1.02)

    def row(tol, loop, mm, mps, dt="", status="completed"):
        return dict(tolerance=tol, loop_seconds=loop, wall_seconds=10 * loop, dt=dt,
                    status=status, front_vs_martin_moyce_max_abs_dZ=mm,
                    front_vs_mps_max_abs_dZ=mps)
    rows = [row(1e-8, 10, 0.1, 0.1),
            row(1e-4, 5, 0.4, 0.12),            # worse, but within one spacing of MPS
            row(1e-2, 1, 0.1, 0.14),            # more than a spacing further from MPS
            row(1e-2, 0.5, 0.1, 0.1, status="failed: diverged")]
    assert peer.choose(rows, p)["tolerance"] == 1e-4
    assert not peer.as_close_to_experiment(rows[1], p) and peer.as_close_to_experiment(rows[0], p)
    assert peer.choose(rows[2:], p) is None
    rows.append(row(1e-2, 3, 0.1, 0.1, dt=0.001))
    assert peer.choose(rows, p, dt=0.001)["loop_seconds"] == 3
    assert peer.choose(rows, p)["loop_seconds"] == 3     # by loop time, not wall time


def test_timing_is_refused_while_other_processes_keep_the_cores_busy():
    import os
    import subprocess
    import sys
    assert peer.wait_for_quiet(0.0, threshold=1.01, probe=0.2) <= 1.0
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                for _ in range(os.cpu_count() or 1)]
    try:
        with pytest.raises(peer.CoresBusy, match="nothing was written"):
            peer.wait_for_quiet(1.0, threshold=0.5, probe=0.3)
    finally:
        for sp in spinners:
            sp.kill()
            sp.wait()


def test_pysph_runs_with_passive_openmp_threads_and_the_swept_step():
    env = peer.pysph_env("/tmp/peer-venv-absent", threads=2)
    assert env["OMP_WAIT_POLICY"] == "PASSIVE" and env["OMP_NUM_THREADS"] == "2"
    cmd = peer.pysph_command("/v/bin/python", "/o", 0.7, "sisph", 0.0025, openmp=False)
    assert cmd[:3] == ["/v/bin/pysph", "run", "dam_break_2d"] and "--openmp" not in cmd
    assert cmd[cmd.index("--timestep") + 1] == "0.0025"
    assert cmd[cmd.index("--pfreq") + 1] == "8"        # a file every 0.02 s
    assert "--openmp" in peer.pysph_command("/v/bin/python", "/o", 0.7, "wcsph")


def test_suite_skips_cleanly_without_the_peer_environment(tmp_path, capsys):
    out = tmp_path / "out"
    rc = bench_main(["peer", "--peer-venv", str(tmp_path / "absent"), "--out", str(out)])
    assert rc == 0
    err = capsys.readouterr().err
    assert "peer suite skipped" in err and "--setup-peer" in err
    assert not out.exists()
    with pytest.raises(peer.PeerUnavailable, match="no PySPH environment"):
        peer.ensure_pysph_venv(str(tmp_path / "absent"), install=False)


def test_results_files_round_trip(tmp_path):
    import csv
    row = {c: "" for c in peer.COLUMNS}
    row.update(code="isph_teach", scheme="delta-isph", tolerance=1e-4, threads=2,
               wall_seconds=1.5, T=np.array([0.0, 0.06, 0.2]), Z=np.array([1.0, 1.01, 1.1]))
    from isph_teach.bench.results import write_csv
    write_csv(tmp_path / "p.csv", peer.COLUMNS, [row], ["commit x", "command y"])
    lines = (tmp_path / "p.csv").read_text().splitlines()
    assert lines[:2] == ["# commit x", "# command y"]
    got = next(csv.DictReader(lines[2:]))
    assert got["code"] == "isph_teach" and float(got["wall_seconds"]) == 1.5
    peer.write_fronts([row], tmp_path / "f.csv")
    fr = list(csv.DictReader((tmp_path / "f.csv").read_text().splitlines()))
    assert [float(r["T"]) for r in fr] == [0.0, 0.06, 0.2]     # one per 0.05 of T
    assert 0.0 <= peer.cpu_busy(0.05) <= 1.0 or math.isnan(peer.cpu_busy(0.05))


def test_our_settings_add_larger_cfls_at_the_loosest_tolerance():
    assert peer.settings([1e-8, 1e-2], [0.6, 1.0]) == [(1e-8, 0.3), (1e-2, 0.3), (1e-2, 0.6),
                                                       (1e-2, 1.0)]
    assert peer.settings([1e-4], []) == [(1e-4, 0.3)]
