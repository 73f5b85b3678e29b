"""A scheme written outside the package, through the scheme protocol only
(isph_teach.schemes.base): the adjoint pressure equation of eq. (3), no delta term, with
particle shifting on by default (the paper: "a shifting step can then be carried out").
tests/test_custom_scheme.py registers it and runs it on every scene."""
from dataclasses import dataclass

from isph_teach.pressure.system import AdjointPressureEquation
from isph_teach.schemes import Scheme


@dataclass(frozen=True)
class ShiftedISPH(Scheme):
    name = "isph-shifted"
    summary = "D-G+ pressure equation (eq. 3) with particle shifting"
    default_shifting = True

    def pressure_equation(self):
        return AdjointPressureEquation(delta=0.0)

    def default_preconditioner(self, model):
        return "jacobi"     # like isph: its slow modes are the checkerboard
