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


def test_scenes_lists_every_declared_parameter_with_unit_and_default(capsys):
    from isph_teach import SCENES
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    blocks = {b.splitlines()[0].split(":")[0]: b for b in out.strip().split("\n\n")}
    assert set(blocks) == set(SCENES)
    for name, cls in SCENES.items():
        params = cls.parameters()
        assert "h_factor" in params and len(params) > 1
        for key, p in params.items():
            line = next(ln for ln in blocks[name].splitlines() if ln.split()[:1] == [key])
            default = "auto" if p.default is None else str(p.default)
            assert f"default {default}" in line and f"[{p.unit}]" in line, line
    # the options a scene recommends: spheric2 and the dam break list them per scheme, the
    # others none
    for name in ("spheric2", "dambreak"):
        assert "delta-isph     wall-contact 0.75, pair-separation 0.5, volume-correction 0.02" \
            in blocks[name]
    assert all("recommends" not in b for n, b in blocks.items()
               if n not in ("spheric2", "dambreak"))


def test_a_scene_parameter_is_a_declared_attribute_and_cannot_be_changed():
    from isph_teach import make_scene
    from isph_teach.scenes.hydrostatic import HydrostaticScene
    sc = make_scene("hydrostatic", 8, depth=0.5)
    assert sc.depth == 0.5 and HydrostaticScene.depth.unit == "m"
    with pytest.raises(AttributeError, match="fixed when the scene is made"):
        sc.depth = 2.0
    with pytest.raises(AttributeError):
        sc.colour      # no parameter lookup by name: unknown attributes do not exist
