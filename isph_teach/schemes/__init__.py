"""Schemes as objects (:mod:`.base`: the protocol and the registry), one module per scheme,
and the step they share (:mod:`.step`: eqs. 1-7), shifting and the time-step rule.

``SCHEMES`` maps a name to its class; :func:`make_scheme` builds one by name. A new scheme
is a new :class:`Scheme` subclass and one :func:`register` call (the line below for the
built-in ones).
"""
from .base import PAPER_ONLY, SCHEMES, Scheme, make_scheme, register, scheme_class, unregister
from .brookshaw_isph import BrookshawISPH
from .delta_isph import DeltaISPH
from .isph import ISPH
from .step import StepRecord, advance, build_pressure_system
from .timestep import TimeStepRule

for _cls in (ISPH, DeltaISPH, BrookshawISPH):      # the registry line
    register(_cls)

__all__ = ["PAPER_ONLY", "SCHEMES", "Scheme", "ISPH", "DeltaISPH", "BrookshawISPH", "make_scheme",
           "register", "unregister", "scheme_class", "StepRecord", "advance",
           "build_pressure_system", "TimeStepRule"]
