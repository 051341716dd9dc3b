"""Closed-form signals evaluated by Drake in C++: ``SymbolicVectorSystem`` for the loop.

Calling back into Python costs microseconds, and the systems around the control law are
evaluated at every integrator stage, so the ones that are closed-form expressions (the
desired trajectory, the friction, a disturbance, ``M_hat(q) u`` of a small arm, the encoder's
rounding) are Drake ``SymbolicVectorSystem`` systems, which evaluate their expressions in C++.

Two facts of Drake 1.51 shape this module:

- A ``SymbolicVectorSystem`` without state aborts the process when it sits in a diagram with
  continuous state: the diagram asks every subsystem for its time derivatives, and this
  system demands dynamics (``DRAKE_DEMAND(dynamics_.size() > 0)`` in
  ``symbolic_vector_system.cc``). So each one here carries one continuous state whose
  derivative is zero: it never changes, never enters an output, and the integrator's error
  estimate for it is exactly zero. (A discrete-time one is refused for the same reason.)
- Drake's expressions share no common subexpressions: a term written twice is evaluated
  twice. So the expressions are written factored, each transcendental function once per
  output where the formula allows.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Variable
from pydrake.systems.primitives import SymbolicVectorSystem


def expression_system(*, outputs, time: Variable | None = None, inputs=(),
                      parameters=(), name: str = "") -> SymbolicVectorSystem:
    """A ``SymbolicVectorSystem`` that outputs ``outputs`` (expressions of ``time``, the
    ``inputs`` and the ``parameters`` variables), with the constant state it needs to live in
    a continuous diagram (see the module docstring).

    Its one input port takes the ``inputs`` in order; its parameters are one numeric
    parameter vector in the order of ``parameters``.
    """
    constant = Variable(f"{name or 'expression'}_constant_state")
    system = SymbolicVectorSystem(
        time=time, state=[constant], dynamics=[0.0 * constant],
        input=np.asarray(list(inputs), dtype=object),
        parameter=np.asarray(list(parameters), dtype=object),
        output=np.asarray(list(outputs), dtype=object))
    if name:
        system.set_name(name)
    return system
