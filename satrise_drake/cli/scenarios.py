"""``satrise-drake scenarios``: the shipped scenarios."""

from __future__ import annotations

from satrise_drake.assembly.scenario import shipped_scenarios


def add_parser(commands):
    return commands.add_parser("scenarios", help="list the shipped scenarios")


def run(args) -> int:
    for name, path in shipped_scenarios().items():
        print(f"{name}\t{path}")
    return 0
