"""Runs: simulate a scenario into plain data."""

from satrise_drake.runs.compare import PAPER_ORDER, compare
from satrise_drake.runs.run import ARRAY_DOC, Run, Summary
from satrise_drake.runs.simulate import (
    Experiment,
    Runner,
    build_experiment,
    configure_simulator,
    make_simulator,
    simulate,
)

__all__ = [
    "ARRAY_DOC",
    "PAPER_ORDER",
    "Experiment",
    "Run",
    "Runner",
    "Summary",
    "build_experiment",
    "compare",
    "configure_simulator",
    "make_simulator",
    "simulate",
]
