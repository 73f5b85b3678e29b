"""What every scene shares: declared parameters (with units and allowed ranges), resolution,
smoothing length and the particle lattice. A scene builds only what it needs."""
import json
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Param:
    default: object
    unit: str
    doc: str
    lo: float | None = None       # allowed range for numbers (inclusive), None = open
    hi: float | None = None
    kind: str = "float"           # float | bool | probes | gauges

    def check(self, name, value):
        if value is None and self.default is None:
            return None
        if self.kind == "bool":
            words = {"true": True, "on": True, "yes": True, "1": True,
                     "false": False, "off": False, "no": False, "0": False}
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            if isinstance(value, (int, float)) and value in (0, 1):
                return bool(value)
            if isinstance(value, str) and value.strip().lower() in words:
                return words[value.strip().lower()]
            raise ValueError(f"parameter {name} must be on or off (true/false, 1/0), "
                             f"got {value!r}")
        if self.kind == "float":
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"parameter {name} must be a number, got {value!r}") from None
            if not math.isfinite(v):
                raise ValueError(f"parameter {name} must be finite, got {value!r}")
            if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
                raise ValueError(
                    f"parameter {name} = {v:g} is outside the allowed range "
                    f"[{self.lo if self.lo is not None else '-inf'}, "
                    f"{self.hi if self.hi is not None else 'inf'}] {self.unit}".rstrip()
                )
            return v
        if isinstance(value, str):
            try:
                value = json.loads(value)
            except json.JSONDecodeError:
                raise ValueError(
                    f"parameter {name} must be a JSON list, e.g. "
                    + ('[["P1", 0.5, 0.01]]' if self.kind == "probes" else '[["H1", 0.5]]')
                ) from None
        width = 3 if self.kind == "probes" else 2
        try:
            out = [(str(e[0]),) + tuple(float(c) for c in e[1:]) for e in value]
            ok = all(len(e) == width and all(map(math.isfinite, e[1:])) for e in out)
        except (TypeError, ValueError, IndexError):
            ok = False
        if not ok:
            shape = "[name, x, y]" if self.kind == "probes" else "[name, x]"
            raise ValueError(f"parameter {name} must be a list of {shape} entries, got {value!r}")
        return out


NUMERICS = {
    "h_factor": Param(1.3, "dx", "smoothing length h / dx", 1.0, 2.0),
}


class Scene:
    """Base class. Subclasses set ``name``, ``reference_length`` (text), ``PARAMS`` and
    implement ``build(wall_layers) -> (Model, State)``, ``metrics(result)``."""

    name = "scene"
    summary = ""
    reference_length = ""
    PARAMS: dict = {}
    pressure_probes = ()
    height_gauges = ()

    def __init__(self, resolution, kernel="wendland_c2", **params):
        try:
            res = float(resolution)
        except (TypeError, ValueError):
            raise ValueError(f"resolution must be a number, got {resolution!r}") from None
        if not math.isfinite(res) or res <= 0:
            raise ValueError(
                f"resolution must be a positive number of particles per "
                f"{self.reference_length}, got {resolution!r}"
            )
        if res < 4 or res > 2000:
            raise ValueError(
                f"resolution {res:g} is outside the supported range 4 ... 2000 particles per "
                f"{self.reference_length}"
            )
        self.resolution = res
        self.kernel = kernel
        allowed = {**self.PARAMS, **NUMERICS}
        unknown = sorted(set(params) - set(allowed))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {', '.join(unknown)} for scene {self.name!r}; "
                f"valid: {', '.join(sorted(allowed))}"
            )
        self.params = {k: p.check(k, params.get(k, p.default)) for k, p in allowed.items()}
        self.validate()

    def validate(self):
        """Checks that involve several parameters (subclasses)."""

    def __getattr__(self, key):
        params = self.__dict__.get("params", {})
        if key in params:
            return params[key]
        raise AttributeError(key)

    @property
    def dx(self):
        return self.reference_value() / self.resolution

    @property
    def h(self):
        return self.params["h_factor"] * self.dx

    def reference_value(self):
        raise NotImplementedError

    def resolved_parameters(self):
        return dict(scene=self.name, resolution=self.resolution, kernel=self.kernel,
                    dx=self.dx, h=self.h, **self.params)

    def step_series(self, state, model):
        """Scene-specific numbers recorded every step (e.g. the surge front)."""
        return {}

    def probes(self):
        return list(self.pressure_probes), list(self.height_gauges)

    def failure_hint(self, message):
        """Scene-specific advice appended to a failed run's error ``message`` (or None)."""
        return None


def block(x0, x1, y0, y1, dx):
    """Lattice points at cell centres of [x0, x1] x [y0, y1], spacing dx."""
    nx = max(int(round((x1 - x0) / dx)), 1)
    ny = max(int(round((y1 - y0) / dx)), 1)
    xs = x0 + dx * (np.arange(nx) + 0.5)
    ys = y0 + dx * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return gx.ravel().copy(), gy.ravel().copy()


def tank_walls(x0, x1, y0, top, dx, layers, lid=False):
    """Floor and two side walls of a tank [x0, x1] above y0, up to ``top``, ``layers`` deep;
    with ``lid``, also a roof above ``top``."""
    from ..walls import lattice_walls
    t = layers * dx
    xs = [(x0 - t, x1 + t), (x0 - t, x0), (x1, x1 + t)]
    ys = [(y0 - t, y0), (y0, top), (y0, top)]
    if lid:
        xs.append((x0 - t, x1 + t))
        ys.append((top, top + t))
    return lattice_walls(xs, ys, dx)
