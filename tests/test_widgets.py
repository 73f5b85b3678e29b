"""The notebook slider helper: one static call with the defaults under test."""
import pytest

from isph_teach import widgets


def test_static_mode_calls_once_with_the_defaults(monkeypatch):
    monkeypatch.setenv("ISPH_TEACH_STATIC", "1")
    calls = []
    out = widgets.explore(lambda scheme, cfl: calls.append((scheme, cfl)) or "done",
                          scheme=["delta-isph", "isph"], cfl=(0.05, 2.0, 0.05, 0.3))
    assert out == "done" and calls == [("delta-isph", 0.3)]


def test_interactive_mode_builds_one_control_per_argument(monkeypatch):
    pytest.importorskip("ipywidgets")
    monkeypatch.setenv("ISPH_TEACH_STATIC", "0")
    w = widgets.explore(lambda n, kind: None, n=(1, 10, 1, 4), kind=["a", "b"])
    names = {c.description for c in w.widget.children if hasattr(c, "description")}
    assert {"n", "kind"} <= names


def test_a_bad_control_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("ISPH_TEACH_STATIC", "1")
    with pytest.raises(ValueError, match="min, max, step, default"):
        widgets.explore(lambda x: None, x=())
