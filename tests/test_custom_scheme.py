"""A new scheme is one new file (tests/custom_scheme.py) and one register() call; it then
runs on every scene, from the Python API and from the command line."""
import numpy as np
import pytest

from isph_teach import SCENES, SCHEMES, register, run
from isph_teach.cli import main
from isph_teach.schemes import unregister

from custom_scheme import ShiftedISPH
from test_scenes_and_schemes import SMOKE


@pytest.fixture
def shifted():
    register(ShiftedISPH)          # the registry line
    yield ShiftedISPH
    unregister(ShiftedISPH.name)


@pytest.mark.parametrize("scene", list(SCENES))
def test_the_new_scheme_runs_on_every_scene(shifted, scene):
    res, t = SMOKE[scene]
    r = run(scene, "isph-shifted", resolution=res, t_end=t)
    s = r.summary()
    assert s["status"] == "completed" and s["ppe_failures"] == 0 and s["scheme"] == "isph-shifted"
    assert r.scheme.shifting and np.all(np.isfinite(r.state.p))


def test_the_new_scheme_is_not_isph_and_the_cli_knows_it(shifted, tmp_path):
    a = run("dambreak", "isph-shifted", resolution=8, t_end=0.02)
    b = run("dambreak", "isph", resolution=8, t_end=0.02)
    assert not np.array_equal(a.state.x, b.state.x)       # shifting moved the particles
    assert main(["run", "hydrostatic", "--scheme", "isph-shifted", "--resolution", "8",
                 "--t-end", "0.02", "--out", str(tmp_path / "r"), "--quiet"]) == 0
    with pytest.raises(ValueError, match="no delta term"):
        run("hydrostatic", "isph-shifted", resolution=8, t_end=0.02, delta=0.1)


def test_a_new_scheme_gets_the_recommendation_of_the_scheme_it_derives_from(shifted):
    # spheric2 recommends the contact and the separation for a scheme it does not name; the
    # dam break recommends its options to delta-isph, and so to a subclass of it
    from dataclasses import dataclass
    from isph_teach import make_scene, make_scheme
    from isph_teach.schemes.delta_isph import DeltaISPH

    @dataclass(frozen=True)
    class DeltaVariant(DeltaISPH):
        name = "delta-variant"
    opts = lambda s: (s.wall_contact, s.pair_separation, s.volume_correction)   # noqa: E731
    assert opts(make_scheme("isph-shifted").resolved(make_scene("spheric2", 8))) \
        == (0.75, 0.5, 0.0)
    assert DeltaVariant.lineage() == ("delta-variant", "delta-isph")
    assert opts(DeltaVariant().resolved(make_scene("dambreak", 8))) == (0.75, 0.5, 0.02)
    assert opts(make_scheme("isph-shifted").resolved(make_scene("dambreak", 8))) \
        == (0.0, 0.0, 0.0)


def test_unregistered_schemes_are_unknown():
    assert "isph-shifted" not in SCHEMES
    with pytest.raises(ValueError, match="unknown scheme 'isph-shifted'"):
        run("hydrostatic", "isph-shifted", resolution=8, t_end=0.02)
