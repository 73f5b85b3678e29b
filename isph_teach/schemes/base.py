"""The scheme protocol: what a scheme declares, and the registry that names schemes.

A scheme is a frozen dataclass deriving from :class:`Scheme`. Its fields are the switches a
user sets (delta, alpha, shifting, the solver, ...); its class declares what makes it that
scheme, each in one place:

* ``name`` and ``summary`` (the registry key and one line for ``isph-teach``);
* ``coefficients``: which of the stabilisation coefficients ``delta`` (eq. 11) and
  ``alpha`` (eq. 8) it has, with ``default_delta`` / ``default_alpha``; a scheme without a
  coefficient rejects a non-zero value;
* ``default_shifting``: particle shifting when the user and the scene leave it unset;
* :meth:`Scheme.pressure_equation`: the pressure system it solves
  (:mod:`isph_teach.pressure.system`);
* :meth:`Scheme.momentum_diffusion`: an extra acceleration in the velocity prediction
  (eq. 8), or None;
* :meth:`Scheme.velocity_gradient`: the pressure gradient of the velocity correction (eq. 6);
* :meth:`Scheme.needs_free_surface`: whether the step detects free-surface particles;
* :attr:`Scheme.wall_reach`: how many kernel radii its stencil reaches into a wall;
* :meth:`Scheme.default_preconditioner`.

The time step (:mod:`isph_teach.schemes.step`) asks the scheme each of these and branches on
nothing else, so a new scheme is one new class (see ``tests/test_custom_scheme.py``) and one
:func:`register` call.
"""
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace
from typing import ClassVar

from ..pressure.volume_correction import check_form as check_volume_form
from ..scenes.base import THREE_OPTIONS, parse_switch
from ..solvers.linear import SolverSettings
from ..sph import operators as op
from .wall_contact import ALLOWED as CONTACT_ALLOWED, allowed_distance as contact_allowed

SCHEMES = {}       # name -> Scheme subclass (filled by register)
# the options outside the paper that a scene may recommend (Scene.recommended_treatment)
TREATMENT = tuple(THREE_OPTIONS)      # wall_contact, pair_separation, volume_correction
# the paper's scheme whatever the scene recommends: run(scene, scheme, **PAPER_ONLY)
PAPER_ONLY = {k: 0.0 for k in TREATMENT}


def register(cls):
    """Add a scheme class to the registry under ``cls.name`` (usable as a decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Scheme)) or not cls.name:
        raise TypeError(f"register() takes a Scheme subclass with a name, got {cls!r}")
    if cls.name in SCHEMES and SCHEMES[cls.name] is not cls:
        raise ValueError(f"a scheme named {cls.name!r} is already registered "
                         f"({SCHEMES[cls.name].__module__}.{SCHEMES[cls.name].__qualname__})")
    SCHEMES[cls.name] = cls
    return cls


def unregister(name):
    """Remove a scheme from the registry (for a scheme defined in a lesson or a test)."""
    SCHEMES.pop(name, None)


def scheme_class(name):
    try:
        return SCHEMES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}") \
            from None


def make_scheme(name, **options):
    """The scheme ``name`` with ``options`` (its fields: delta, alpha, shifting, solver, ...)."""
    cls = scheme_class(name)
    fields_ = cls.option_names()
    unknown = sorted(set(options) - set(fields_))
    if unknown:
        raise ValueError(f"unknown option(s) {', '.join(unknown)} for scheme {name!r}; "
                         f"valid: {', '.join(fields_)}")
    return cls(**options)


def schemes_with(coefficient):
    """Names of the registered schemes that have ``coefficient`` ('delta' or 'alpha')."""
    return [n for n, c in SCHEMES.items() if coefficient in c.coefficients]


def _in_unit_interval(v):
    """A number (not a bool) in [0, 1]."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1


@dataclass(frozen=True)
class Scheme(ABC):
    """A scheme and its switches (fields), and the declarations that make it that scheme.

    delta: coefficient of the implicit pressure diffusion, eq. (11) (dimensionless, >= 0;
    None: the scheme's default, 0 for a scheme without the term);
    alpha: coefficient of the momentum diffusion, eq. (8) (dimensionless, >= 0);
    shifting: particle shifting (Skillen et al. 2013, :mod:`isph_teach.schemes.shifting`);
    None means "the default": the scene's recommendation, else the scheme's
    ``default_shifting`` (see :meth:`resolved`);
    shifting_coefficient: A in dr = -A h |u| dt grad C (None: 2, or the scene's value);
    shifting_correct_velocity: Taylor-correct the velocity to the shifted position
    (None: off, or the scene's value);
    free_surface_threshold: a particle with div r below it is a free-surface particle
    (2 in a full 2D support; Lee et al. 2008 use 1.5), for schemes and shifting that
    detect the surface;
    renormalise: renormalised G- inside the delta term (the paper: no noticeable change);
    volume_correction: beta of the relaxed density invariance added to the pressure
    equation (0: off, the paper's scheme; :mod:`isph_teach.pressure.volume_correction`);
    like ``pair_separation`` and ``wall_contact``, None means the scene's recommendation
    (``Scene.recommended_treatment``), else 0;
    volume_correction_form: "per-time" (beta per reference step 0.3 sigma / U, the default:
    it does not feed back into an adaptive step) or "per-step" (beta per step taken);
    pair_separation: fluid particles closer than this many dx to another particle are
    pushed apart after each step (0: off, the paper's scheme; 0.5 pushes only pairs;
    :mod:`isph_teach.schemes.pair_separation`);
    wall_contact: no fluid particle ends a step closer than this many dx to a wall particle
    (0: off, the paper's scheme; else in (1/sqrt 2, 1], e.g. 0.75;
    :mod:`isph_teach.schemes.wall_contact`);
    solver: how the pressure system is solved (:class:`~isph_teach.solvers.linear.SolverSettings`).
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    coefficients: ClassVar[tuple] = ()
    default_delta: ClassVar[float] = 0.0
    default_alpha: ClassVar[float] = 0.0
    default_shifting: ClassVar[bool] = False

    delta: float | None = None
    alpha: float | None = None
    shifting: bool | None = None
    shifting_coefficient: float | None = None
    shifting_correct_velocity: bool | None = None
    free_surface_threshold: float = 1.5
    renormalise: bool = False
    volume_correction: float | None = None
    volume_correction_form: str = "per-time"
    pair_separation: float | None = None
    wall_contact: float | None = None
    solver: SolverSettings = field(default_factory=SolverSettings)

    @classmethod
    def option_names(cls):
        """The fields a user may set (the keywords of the constructor and of run())."""
        return [f.name for f in cls.__dataclass_fields__.values() if f.init]

    def __post_init__(self):
        for key in ("shifting", "shifting_correct_velocity", "renormalise"):
            v = getattr(self, key)
            if v is None and key != "renormalise":
                continue
            object.__setattr__(self, key, parse_switch(v, key))
        for key, default in (("delta", self.default_delta), ("alpha", self.default_alpha)):
            v = getattr(self, key)
            has = key in self.coefficients
            if v is None:
                object.__setattr__(self, key, float(default) if has else 0.0)
                continue
            if not (isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) and v >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {v!r}")
            if v > 0 and not has:
                others = ", ".join(schemes_with(key)) or "none registered"
                raise ValueError(f"{key} = {v}: scheme {self.name!r} has no {key} term "
                                 f"(schemes with one: {others})")
            if v > 10:
                raise ValueError(f"{key} = {v} is far outside the useful range 0 ... 1")
        if not (0 < self.free_surface_threshold < 2):
            raise ValueError(
                f"free_surface_threshold must be in (0, 2), got {self.free_surface_threshold}"
            )
        a = self.shifting_coefficient
        if a is not None and not (isinstance(a, (int, float)) and math.isfinite(a)
                                  and 0 < a <= 50):
            raise ValueError(f"shifting_coefficient must be a number in (0, 50], got {a!r}")
        if self.volume_correction is not None and not _in_unit_interval(self.volume_correction):
            raise ValueError(f"volume_correction must be a number in [0, 1] (the fraction of "
                             f"a particle's volume error corrected per reference step), got "
                             f"{self.volume_correction!r}")
        check_volume_form(self.volume_correction_form)
        if self.pair_separation is not None and not _in_unit_interval(self.pair_separation):
            raise ValueError(f"pair_separation must be a distance in dx in [0, 1] (0.5: "
                             f"pairs only), got {self.pair_separation!r}")
        if self.wall_contact is not None and not (_in_unit_interval(self.wall_contact)
                                                  and contact_allowed(self.wall_contact)):
            raise ValueError(f"wall_contact must be {CONTACT_ALLOWED} (below 1/sqrt 2 a "
                             f"particle can pass between wall particles), got "
                             f"{self.wall_contact!r}")
        if not isinstance(self.solver, SolverSettings):
            raise TypeError(f"solver must be a SolverSettings, got {self.solver!r}")

    @classmethod
    def lineage(cls):
        """The scheme's name, then those of the schemes it derives from, e.g.
        ('delta-compact', 'delta-isph') for a subclass of delta-isph."""
        return tuple(dict.fromkeys(c.__dict__["name"] for c in cls.__mro__
                                   if isinstance(c.__dict__.get("name"), str)
                                   and c.__dict__["name"]))

    def resolved(self, scene=None):
        """This scheme with every "default" (None) switch made explicit.

        Shifting left at None follows the scene's ``recommended_shifting()`` when it gives
        one, otherwise the scheme's default (``default_shifting``, A = 2, no velocity
        correction). ``volume_correction``, ``pair_separation`` and ``wall_contact`` left at
        None follow the scene's ``recommended_treatment(self.lineage())``, otherwise 0
        (off). Values the user set are never overridden.
        """
        treatment = scene.recommended_treatment(self.lineage()) if scene is not None else {}
        unset = {k: float(treatment.get(k, 0.0)) for k in TREATMENT
                 if getattr(self, k) is None}
        scheme = replace(self, **unset) if unset else self
        return scheme._resolved_shifting(scene)

    def _resolved_shifting(self, scene):
        rec = scene.recommended_shifting() if (scene is not None and self.shifting is None) \
            else None
        base = rec or {"shifting": self.default_shifting,
                       "shifting_coefficient": 2.0, "shifting_correct_velocity": False}
        defaults = {"shifting_coefficient": 2.0, "shifting_correct_velocity": False, **base}
        changes = {k: defaults[k] for k in ("shifting", "shifting_coefficient",
                                           "shifting_correct_velocity")
                   if getattr(self, k) is None}
        return replace(self, **changes) if changes else self

    # ---- what a scheme declares --------------------------------------------------------
    @abstractmethod
    def pressure_equation(self):
        """The :class:`~isph_teach.pressure.system.PressureEquation` this scheme solves."""

    def momentum_diffusion(self, pairs, vol, ux, uy, p, model):
        """An extra acceleration (ax, ay) of the velocity prediction, or None (default)."""
        return None

    def velocity_gradient(self, pairs, vol, p, model):
        """The pressure gradient of the velocity correction, eq. (6): G+ (default)."""
        return op.gradient_plus(pairs, vol, p)

    def needs_free_surface(self, model):
        """Whether the step detects free-surface particles (default: for shifting only;
        a closed box has no surface to look for)."""
        return bool(self.shifting) and not model.closed_box

    @property
    def wall_reach(self):
        """Kernel radii that the stencil reaches into a wall (1; 2 with the delta term)."""
        return 1

    def default_preconditioner(self, model):
        """The preconditioner that ``preconditioner='auto'`` means for this scheme
        (default: two-level in a scene with walls, Jacobi otherwise)."""
        return "two-level" if model.has_walls else "jacobi"

    def solver_settings(self, model):
        """The solver settings with ``preconditioner='auto'`` made explicit."""
        s = self.solver
        if s.preconditioner != "auto":
            return s
        return replace(s, preconditioner=self.default_preconditioner(model))

    def describe(self):
        """One line: the name, its coefficients, any shifting beyond its default and the options
        outside the paper that are on (options left unset, None, are not named)."""
        text = self.name
        if self.shifting and not self.default_shifting:
            text += f" + shifting (A={self.shifting_coefficient:g}" + (
                ", velocity corrected)" if self.shifting_correct_velocity else ")")
        if self.volume_correction:
            form = ", per step" if self.volume_correction_form == "per-step" else ""
            text += f" + volume correction (beta={self.volume_correction:g}{form})"
        if self.pair_separation:
            text += f" + pair separation ({self.pair_separation:g} dx)"
        if self.wall_contact:
            text += f" + wall contact ({self.wall_contact:g} dx)"
        return text
