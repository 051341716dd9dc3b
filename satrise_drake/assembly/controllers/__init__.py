"""The shipped controllers, one module each (its scenario block, how it is built, what it
applies to, its fair gains); importing a module registers its controller. This list is the
registry's: a new controller is a new module here and its name below
(docs/contributing.md)."""

from satrise_drake.assembly.controllers import adaptive_bounded, pid_antiwindup, saturated_rise

__all__ = ["adaptive_bounded", "pid_antiwindup", "saturated_rise"]
