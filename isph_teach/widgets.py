"""The one way lessons offer sliders: :func:`explore`.

``explore(draw, delta=(0.0, 0.2, 0.01, 0.02), scheme=["delta-isph", "isph"])`` shows one
control per keyword (a slider for ``(min, max, step, default)``, a menu for a list of
choices, the first the default) above an output area. ``draw(**values)`` computes and
returns a matplotlib figure (and may print a line of numbers); each time a control is let
go (``continuous_update=False``) the area is cleared and the new figure drawn in it, so
the cell shows no stray ``Out[...]`` and nothing runs while a slider is being dragged.

In static mode -- ``ISPH_TEACH_STATIC=1`` (``make test`` sets it for nbval), outside a
Jupyter kernel (a script) or without ipywidgets -- ``draw`` is called once with the
defaults and its figure shown as a plain output, so an executed notebook stores
deterministic output. Either way :func:`explore` displays what it made itself and returns
an :class:`Explorer` handle that displays nothing (``.result`` is what ``draw`` last
returned, ``.controls`` the widgets, empty in static mode).
"""
import os
from dataclasses import dataclass, field


def _is_number_spec(spec):
    return (isinstance(spec, (list, tuple)) and len(spec) == 4
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in spec))


def _default(name, spec):
    if _is_number_spec(spec):
        lo, hi, step, value = spec
        if not (lo <= value <= hi) or step <= 0:
            raise ValueError(f"control {name}: (min, max, step, default) needs min <= default "
                             f"<= max and step > 0, got {spec!r}")
        return value
    if isinstance(spec, (list, tuple)) and spec:
        return spec[0]
    raise ValueError(f"control {name} is (min, max, step, default) for a number or a list of "
                     f"choices, got {spec!r}")


def static_mode():
    """True under test (ISPH_TEACH_STATIC), outside a Jupyter kernel, or without ipywidgets."""
    if os.environ.get("ISPH_TEACH_STATIC", "") not in ("", "0"):
        return True
    try:
        import ipywidgets  # noqa: F401
        from IPython import get_ipython
    except ImportError:
        return True
    shell = get_ipython()
    return shell is None or not hasattr(shell, "kernel")


def _show(fig):
    """Display a figure once and release it (no second copy from the inline backend)."""
    import matplotlib.pyplot as plt
    from IPython.display import display
    if fig is not None:
        display(fig)
        plt.close(fig)


@dataclass
class Explorer:
    """The controls, the output area and the redraws of one :func:`explore` call."""

    draw: object
    controls: dict = field(default_factory=dict)
    output: object = None
    box: object = None
    redraws: int = 0
    result: object = field(default=None, repr=False)

    def values(self):
        return {k: w.value for k, w in self.controls.items()}

    def redraw(self, change=None):
        with self.output:
            self.output.clear_output(wait=True)
            self.result = self.draw(**self.values())
            _show(self.result)
        self.redraws += 1

    def _ipython_display_(self):
        """Nothing: explore() has displayed the controls (or the static figure) already."""


def explore(draw, **controls):
    """Controls for ``draw``'s keyword arguments, redrawing its figure (module docstring)."""
    if not controls:
        raise ValueError("explore() needs at least one control, e.g. delta=(0, 0.2, 0.01, 0.02)")
    defaults = {k: _default(k, v) for k, v in controls.items()}
    if static_mode():
        out = draw(**defaults)
        if out is not None and hasattr(out, "savefig"):
            _show_static(out)
        return Explorer(draw, result=out, redraws=1)
    import ipywidgets as w
    made = {}
    for k, spec in controls.items():
        if _is_number_spec(spec):
            lo, hi, step, val = spec
            integer = all(isinstance(v, int) for v in spec)
            cls = w.IntSlider if integer else w.FloatSlider
            extra = {} if integer else {"readout_format": _format(step)}
            made[k] = cls(min=lo, max=hi, step=step, value=val, description=k,
                          continuous_update=False, **extra)
        else:
            made[k] = w.Dropdown(options=list(spec), value=spec[0], description=k)
    output = w.Output()
    box = w.VBox([w.HBox(list(made.values())), output])
    ex = Explorer(draw, made, output, box)
    for widget in made.values():
        widget.observe(ex.redraw, names="value")
    from IPython.display import display
    display(box)
    ex.redraw()
    return ex


def _format(step):
    """Slider readout with as many decimals as the step has (values printed rounded)."""
    text = f"{step:.10f}".rstrip("0")
    decimals = len(text.split(".")[1]) if "." in text else 0
    return f".{max(decimals, 1)}f"


def _show_static(fig):
    try:
        from IPython import get_ipython
        if get_ipython() is not None:
            _show(fig)
    except ImportError:
        pass
