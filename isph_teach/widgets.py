"""The one way notebooks offer sliders: :func:`explore`.

In Jupyter, ``explore(func, cfl=(0.1, 2.0, 0.1, 0.3))`` shows a slider per control and a
"Run" button (a run takes seconds, so nothing runs on every slider move). Under test —
``ISPH_TEACH_STATIC=1``, as ``make test`` sets for nbval, or without ipywidgets — it calls
``func`` once with the defaults, so the notebook still shows (and checks) a result.
"""
import os


def _default(spec):
    if isinstance(spec, (list, tuple)) and len(spec) == 4 and all(
            isinstance(v, (int, float)) for v in spec):
        return spec[3]
    if isinstance(spec, (list, tuple)) and spec:
        return spec[0]
    raise ValueError(f"a control is (min, max, step, default) or a list of choices, got {spec!r}")


def static_mode():
    if os.environ.get("ISPH_TEACH_STATIC", "") not in ("", "0"):
        return True
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        return True
    return False


def explore(func, **controls):
    """Call ``func(**values)`` from sliders (or once with the defaults in static mode).

    Each control is ``(min, max, step, default)`` for a number or a list of choices (the
    first is the default). Returns what ``func`` returned in static mode, else the widget.
    """
    defaults = {k: _default(v) for k, v in controls.items()}
    if static_mode():
        return func(**defaults)
    import ipywidgets as w
    widgets = {}
    for k, spec in controls.items():
        if isinstance(spec, (list, tuple)) and len(spec) == 4 and all(
                isinstance(v, (int, float)) for v in spec):
            lo, hi, step, val = spec
            cls = w.IntSlider if all(isinstance(v, int) for v in spec) else w.FloatSlider
            widgets[k] = cls(min=lo, max=hi, step=step, value=val, description=k,
                             continuous_update=False)
        else:
            widgets[k] = w.Dropdown(options=list(spec), value=spec[0], description=k)
    return w.interact_manual(func, **widgets)
