"""The scene contract: every hook a scene offers the time loop, and its declared parameters.

A scene is a subclass of :class:`Scene`. It declares each parameter as a class attribute
``name = Param(default, unit, doc, lo, hi)`` (read back as ``scene.name``, a plain value),
implements the three abstract hooks (:meth:`Scene.reference_value`, :meth:`Scene.build`,
:meth:`Scene.metrics`) and overrides whichever optional hook it needs; each optional hook
has a do-nothing default here, so the time loop calls every hook of every scene and never
asks whether a scene has one. A scene builds only what it needs.
"""
import json
import math
from abc import ABC, abstractmethod

import numpy as np

from ..sph.kernels import get_kernel


# the three options outside the paper at the values a scene recommends them with (wall contact
# 0.75 dx, pair separation 0.5 dx, volume correction beta = 0.02 per time; measured in
# data/spheric2/README.md, data/bench/README.md and data/wall_impact/README.md)
THREE_OPTIONS = {"wall_contact": 0.75, "pair_separation": 0.5, "volume_correction": 0.02}

SWITCH_WORDS = {"true": True, "on": True, "yes": True, "1": True,
                "false": False, "off": False, "no": False, "0": False}


def parse_switch(value, what):
    """An on/off value as a bool: True/False, 1/0 or the words on/off, true/false, yes/no
    (for scene parameters and scheme switches alike); ValueError naming ``what``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in SWITCH_WORDS:
        return SWITCH_WORDS[value.strip().lower()]
    raise ValueError(f"{what} must be on or off (True/False, 'on'/'off', 1/0), got {value!r}")


class Param:
    """A declared scene parameter: default, unit, one line of doc, allowed range.

    As a class attribute of a :class:`Scene` it is a descriptor: ``scene.depth`` is the
    value the scene was built with (checked and converted by :meth:`check`); the value
    cannot be changed afterwards (make a new scene). ``default=None`` means "derived from
    other parameters" (the scene's docstring for that parameter says how).
    """

    def __init__(self, default, unit, doc, lo=None, hi=None, kind="float", choices=()):
        self.default, self.unit, self.doc = default, unit, doc
        self.lo, self.hi = lo, hi      # allowed range for numbers (inclusive), None = open
        self.kind = kind               # float | bool | choice | probes | gauges
        self.choices = tuple(choices)  # the allowed words of a "choice" parameter
        self.name = None

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, scene, owner=None):
        if scene is None:
            return self
        return scene._values[self.name]

    def __set__(self, scene, value):
        raise AttributeError(f"scene parameter {self.name} is fixed when the scene is made; "
                             f"make a new scene with {self.name}={value!r}")

    def __repr__(self):
        return (f"Param({self.default!r}, {self.unit!r}, {self.doc!r}, lo={self.lo!r}, "
                f"hi={self.hi!r}, kind={self.kind!r}, choices={self.choices!r})")

    def check(self, name, value):
        if value is None and self.default is None:
            return None
        if self.kind == "bool":
            return parse_switch(value, f"parameter {name}")
        if self.kind == "choice":
            word = value.strip().lower() if isinstance(value, str) else value
            if word not in self.choices:
                raise ValueError(f"parameter {name} must be one of {', '.join(self.choices)}, "
                                 f"got {value!r}")
            return word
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


class Scene(ABC):
    """Base class of every scene: resolution, kernel, smoothing length, declared parameters,
    and the hooks the time loop calls.

    Class attributes a subclass sets: ``name`` (registry key), ``summary`` (one line),
    ``reference_length`` (what ``resolution`` counts particles per), ``snapshot_every``
    (simulated seconds between snapshots, or None for t_end / 10), ``figures`` (the
    ``"module:function"`` that draws a run's figures, ``function(result, out_dir) -> paths``,
    or None; the output layer imports it only when it draws, so a scene never loads
    matplotlib itself).
    """

    name = "scene"
    summary = ""
    reference_length = ""
    snapshot_every = None
    figures = None

    h_factor = Param(1.3, "dx", "smoothing length h / dx", 1.0, 2.0)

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
        get_kernel(kernel)           # an unknown kernel name is an error here, not later
        self.resolution = res
        self.kernel = kernel
        declared = self.parameters()
        unknown = sorted(set(params) - set(declared))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {', '.join(unknown)} for scene {self.name!r}; "
                f"valid: {', '.join(sorted(declared))}"
            )
        self._values = {k: p.check(k, params.get(k, p.default)) for k, p in declared.items()}
        self.validate()

    @classmethod
    def parameters(cls):
        """{name: Param} of every declared parameter, the base's ``h_factor`` last."""
        out = {}
        for klass in reversed(cls.__mro__):
            for key, value in vars(klass).items():
                if isinstance(value, Param):
                    out.pop(key, None)
                    out[key] = value
        h = out.pop("h_factor")
        out["h_factor"] = h
        return out

    def parameter_values(self):
        """{name: value} the scene was built with."""
        return dict(self._values)

    @property
    def dx(self):
        return self.reference_value() / self.resolution

    @property
    def h(self):
        return self.h_factor * self.dx

    def resolved_parameters(self):
        return dict(scene=self.name, resolution=self.resolution, kernel=self.kernel,
                    dx=self.dx, h=self.h, **self._values)

    # ---- hooks every scene implements ------------------------------------------------
    @abstractmethod
    def reference_value(self):
        """The reference length in metres (``resolution`` particles span it)."""

    @abstractmethod
    def build(self, wall_layers):
        """(Model, State) of the initial configuration, walls ``wall_layers`` deep."""

    @abstractmethod
    def metrics(self, result):
        """dict of the scene's numbers for summary.json (errors against its exact or
        reference answer)."""

    # ---- optional hooks (do-nothing defaults) ----------------------------------------
    def validate(self):
        """Checks that involve several parameters (raise ValueError)."""

    def step_series(self, state, model):
        """Scene-specific numbers recorded every step (e.g. the surge front)."""
        return {}

    def probe_locations(self):
        """(pressure probes [(name, x, y)], height gauges [(name, x)]) to sample each step."""
        return [], []

    def after_step(self, state):
        """Called after every step with the state (may change it); returns how many
        particles it changed (0 by default; summed into the run's ``scene_corrections``)."""
        return 0

    # scheme name -> the options outside the paper the scene recommends for it; the entry
    # "*" is for any scheme not named (a custom one); {}: the paper's scheme everywhere
    TREATMENT = {}

    def recommended_treatment(self, scheme):
        """The options outside the paper (``wall_contact``, ``pair_separation``,
        ``volume_correction``) the scene recommends for the scheme named ``scheme`` when the
        user leaves them unset: a dict of some of them (an option left out is off), the
        scene's ``TREATMENT[scheme]`` (else ``TREATMENT["*"]``, else {}, the paper's
        scheme). ``scheme`` may also be a tuple of names, a scheme's own and its parents'
        (``Scheme.lineage()``): the first one the scene names wins, so a subclass of
        delta-isph gets delta-isph's options."""
        names = (scheme,) if isinstance(scheme, str) else tuple(scheme)
        key = next((n for n in names if n in self.TREATMENT), "*")
        return dict(self.TREATMENT.get(key, {}))

    def recommended_shifting(self):
        """Particle-shifting settings the scene recommends when the user leaves shifting
        unset: a dict of shifting, shifting_coefficient, shifting_correct_velocity, or None
        for the scheme's own default."""
        return None
