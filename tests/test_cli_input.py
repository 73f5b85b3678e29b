"""Every value a user types at the command line is checked: exit status 2, one line naming
the parameter and the value, and nothing written."""
import os

import pytest

from isph_teach.cli import main

BASE = ["run", "hydrostatic", "--resolution", "8", "--t-end", "0.05"]
CASES = [
    (["run", "nowhere", "--resolution", "8", "--t-end", "1"], "unknown scene"),
    (BASE + ["--scheme", "wcsph"], "unknown scheme"),
    (["run", "hydrostatic", "--resolution", "-3", "--t-end", "1"], "--resolution"),
    (["run", "hydrostatic", "--resolution", "nan", "--t-end", "1"], "--resolution"),
    (["run", "hydrostatic", "--resolution", "8", "--t-end", "0"], "--t-end"),
    (["run", "hydrostatic", "--resolution", "8", "--t-end", "inf"], "--t-end"),
    (["run", "hydrostatic", "--resolution", "2", "--t-end", "1"], "resolution 2"),
    (BASE + ["--delta", "-0.1"], "--delta"),
    (BASE + ["--delta", "nan"], "--delta"),
    (BASE + ["--scheme", "isph", "--delta", "0.1"], "delta"),
    (BASE + ["--alpha", "abc"], "--alpha"),
    (BASE + ["--cfl", "0"], "--cfl"),
    (BASE + ["--dt", "-1"], "--dt"),
    (BASE + ["--dt", "0.01", "--cfl", "0.3"], "not allowed with"),
    (BASE + ["--rtol", "2"], "rtol"),
    (BASE + ["--solver", "magic"], "--solver"),
    (BASE + ["--shifting-coefficient", "-1"], "shifting_coefficient"),
    (BASE + ["--shifting-coefficient", "nan"], "shifting_coefficient"),
    (BASE + ["--max-ppe-failures", "0"], "--max-ppe-failures"),
    (BASE + ["--checkpoint-every", "0"], "--checkpoint-every"),
    (BASE + ["--set", "colour=blue"], "unknown parameter 'colour'"),
    (BASE + ["--set", "depth"], "KEY=VALUE"),
    (BASE + ["--set", "depth=abc"], "depth"),
    (BASE + ["--set", "depth=-1"], "depth"),
    (BASE + ["--set", "g=nan"], "g"),
    (["run", "dambreak", "--resolution", "8", "--t-end", "0.05", "--set",
      "gauges=[[\"H1\", 9]]"], "gauge H1"),
    (["run", "dambreak", "--resolution", "8", "--t-end", "0.05", "--set",
      "probes=[[\"P1\", 0.1]]"], "probes"),
    (["run", "taylor-green", "--resolution", "8", "--t-end", "0.05", "--set", "Re=-5"], "Re"),
]


@pytest.mark.parametrize("argv, says", CASES, ids=[" ".join(c[0][1:]) for c in CASES])
def test_bad_input_exits_2_with_one_clear_line(argv, says, tmp_path, capsys):
    out = tmp_path / "run"
    try:
        code = main(argv + ["--out", str(out), "--quiet"])
    except SystemExit as exc:        # argparse's own checks
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and says in err[0], err
    assert not os.path.exists(out)
