"""The scalar types of the package's systems: ``float`` (simulation) and Drake's
``AutoDiffXd`` (linearisation, ``satrise-drake margins``).

Drake's own systems convert between them (``System.ToAutoDiffXd``); the package's Python
systems are Drake ``TemplateSystem`` templates over ``SCALARS``, so a whole scenario diagram
converts. Each template's ``float`` instantiation is the plain name (``SaturatedRiseController
= SaturatedRiseController_[float]``), and runs the same code as before: the math is looked up
once per call, as ``self._math`` (``math_for``).
"""

import math

import pydrake.math as drake_math
from pydrake.autodiffutils import AutoDiffXd

SCALARS = (float, AutoDiffXd)


def math_for(T):
    """The elementary functions for scalar type ``T``: Python's ``math`` for float (the fast
    path), Drake's overloads (``pydrake.math``: ``tanh``, ``cosh``, ``sin``, ...) otherwise."""
    return math if T is float else drake_math
