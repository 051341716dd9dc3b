"""Runs: simulate a scenario into plain data, and score it."""

from satrise_drake.runs.compare import Comparison, compare
from satrise_drake.runs.run import ARRAY_DOC, Run, Summary
from satrise_drake.runs.simulate import Runner, configure_simulator, make_simulator, simulate

__all__ = [
    "ARRAY_DOC",
    "Comparison",
    "Run",
    "Runner",
    "Summary",
    "compare",
    "configure_simulator",
    "make_simulator",
    "simulate",
]
