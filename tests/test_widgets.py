"""The notebook slider helper: one static call with the defaults under test; live controls
that redraw into one output area."""
import pytest

from isph_teach import widgets


def test_static_mode_calls_once_with_the_defaults(monkeypatch):
    monkeypatch.setenv("ISPH_TEACH_STATIC", "1")
    calls = []
    ex = widgets.explore(lambda scheme, cfl: calls.append((scheme, cfl)) or "done",
                         scheme=["delta-isph", "isph"], cfl=(0.05, 2.0, 0.05, 0.3))
    assert ex.result == "done" and calls == [("delta-isph", 0.3)] and ex.redraws == 1


def test_live_mode_redraws_when_a_control_moves(monkeypatch):
    pytest.importorskip("ipywidgets")
    monkeypatch.setattr(widgets, "static_mode", lambda: False)
    seen = []
    ex = widgets.explore(lambda n, kind: seen.append((n, kind)) or n, n=(1, 10, 1, 4),
                         kind=["a", "b"])
    assert set(ex.controls) == {"n", "kind"} and seen == [(4, "a")]
    assert all(not getattr(c, "continuous_update", False) for c in ex.controls.values())
    ex.controls["n"].value = 7
    ex.controls["kind"].value = "b"
    assert seen[-2:] == [(7, "a"), (7, "b")] and ex.result == 7 and ex.redraws == 3


def test_slider_readout_is_rounded_to_the_step():
    assert widgets._format(0.01) == ".2f" and widgets._format(0.5) == ".1f"


def test_a_bad_control_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("ISPH_TEACH_STATIC", "1")
    with pytest.raises(ValueError, match="min, max, step, default"):
        widgets.explore(lambda x: None, x=())
    with pytest.raises(ValueError, match="min <= default <= max"):
        widgets.explore(lambda x: None, x=(0.0, 1.0, 0.1, 2.0))
