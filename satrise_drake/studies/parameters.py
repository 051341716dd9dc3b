"""What a sweep varies: scenario fields addressed by path, set or scaled, on a grid or drawn
from a distribution with a seed."""


import copy
import dataclasses
import itertools
import re
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.scenario import Scenario, validate_scenario

_NAME = r"[A-Za-z_][A-Za-z0-9_-]*"
_PATH = re.compile(rf"^({_NAME}(?:\.{_NAME})*)(?:\[(\d+)\])?$")
DISTRIBUTIONS = ("values", "uniform", "loguniform", "normal")


@dataclass
class Parameter:
    """One varied field of the scenario.

    ``path`` names a number or a list of numbers of the scenario, dotted as in its YAML, with an
    optional index: ``initial_position_deg[0]``, ``friction.coulomb_nm``, ``payload.mass_kg``,
    ``controllers.saturated-rise.gains.beta``, ``sensors.encoder.counts_per_rev``. Exactly one of ``values`` (a grid), ``uniform`` or
    ``loguniform`` (``[low, high]``) or ``normal`` (``[mean, std]``) gives its values. With
    ``scale: true`` a value multiplies the base scenario's (every entry of a list without index);
    otherwise it replaces it (every entry of a list without index).
    """

    path: str = ""
    values: list[float] = field(default_factory=list)
    uniform: list[float] = field(default_factory=list)
    loguniform: list[float] = field(default_factory=list)
    normal: list[float] = field(default_factory=list)
    scale: bool = False

    def check(self, base: Scenario) -> None:
        """Raises ValueError naming what is wrong with this parameter against ``base``."""
        given = [name for name in DISTRIBUTIONS if getattr(self, name)]
        if len(given) != 1:
            raise ValueError(f"sweep parameter {self.path!r} needs exactly one of "
                             f"{', '.join(DISTRIBUTIONS)}; got {given or 'none'}")
        kind = given[0]
        spec = np.asarray(getattr(self, kind), dtype=float)
        if not np.all(np.isfinite(spec)):
            raise ValueError(f"sweep parameter {self.path!r}: {kind} must be finite")
        if kind != "values" and spec.size != 2:
            raise ValueError(f"sweep parameter {self.path!r}: {kind} takes two numbers")
        if kind in ("uniform", "loguniform") and not spec[0] < spec[1]:
            raise ValueError(f"sweep parameter {self.path!r}: {kind} needs low < high")
        if kind == "loguniform" and spec[0] <= 0:
            raise ValueError(f"sweep parameter {self.path!r}: loguniform needs low > 0")
        if kind == "normal" and spec[1] < 0:
            raise ValueError(f"sweep parameter {self.path!r}: normal needs std >= 0")
        apply_value(copy.deepcopy(base), self.path, float(spec[0]), scale=self.scale)

    @property
    def is_grid(self) -> bool:
        return bool(self.values)

    def draw(self, rng: np.random.Generator) -> float:
        if self.uniform:
            return float(rng.uniform(*self.uniform))
        if self.loguniform:
            low, high = np.log(self.loguniform)
            return float(np.exp(rng.uniform(low, high)))
        return float(rng.normal(*self.normal))


def apply_value(scenario: Scenario, path: str, value: float, *, scale: bool = False) -> None:
    """Sets (or scales) the number at ``path`` of ``scenario`` in place.

    Raises:
        ValueError: naming the path if it is malformed, unknown or not numeric.
    """
    match = _PATH.match(path or "")
    if not match:
        raise ValueError(f"sweep parameter path {path!r} is not of the form 'a.b' or 'a.b[i]'")
    names, index = match.group(1).split("."), match.group(2)
    owner = scenario
    for name in names[:-1]:
        if isinstance(owner, dict) and name in owner:
            owner = owner[name]  # a block of the controllers' or sensors' mapping
        elif dataclasses.is_dataclass(owner) and hasattr(owner, name):
            owner = getattr(owner, name)
        else:
            raise ValueError(f"sweep parameter path {path!r}: no field {name!r}")
    leaf = names[-1]
    if not dataclasses.is_dataclass(owner) or leaf not in {f.name for f in dataclasses.fields(owner)}:
        raise ValueError(f"sweep parameter path {path!r}: no field {leaf!r}")
    current = getattr(owner, leaf)
    if isinstance(current, bool) or not isinstance(current, (int, float, list)):
        raise ValueError(f"sweep parameter path {path!r} is not a number or a list of numbers")
    if isinstance(current, list):
        current = [float(v) for v in current]
        if not current:
            raise ValueError(f"sweep parameter path {path!r}: the list is empty in the base "
                             "scenario (give it entries there first)")
        if index is not None:
            i = int(index)
            if i >= len(current):
                raise ValueError(f"sweep parameter path {path!r}: index out of range "
                                 f"(the list has {len(current)} entries)")
            current[i] = current[i] * value if scale else value
        else:
            current = [v * value if scale else value for v in current]
        setattr(owner, leaf, current)
    else:
        if index is not None:
            raise ValueError(f"sweep parameter path {path!r}: the field is a number, not a list")
        setattr(owner, leaf, float(current) * value if scale else float(value))


def cases(parameters: list[Parameter], samples: int, seed: int) -> list[dict[str, float]]:
    """The parameter values of every case: the grid of the ``values`` parameters, crossed
    with ``samples`` draws of the others (one ``numpy`` generator seeded with ``seed``, drawn
    in case order, so the list depends on nothing but the configuration)."""
    grid = [p for p in parameters if p.is_grid]
    random = [p for p in parameters if not p.is_grid]
    rng = np.random.default_rng(seed)
    draws = [{p.path: p.draw(rng) for p in random} for _ in range(samples if random else 1)]
    out = []
    for combination in itertools.product(*[p.values for p in grid]):
        for draw in draws:
            values = {p.path: float(v) for p, v in zip(grid, combination)}
            values.update(draw)
            out.append(values)
    return out


def scenario_for(base: Scenario, parameters: list[Parameter], values: dict[str, float]) -> Scenario:
    """``base`` with the case's values applied (validated)."""
    scenario = copy.deepcopy(base)
    for p in parameters:
        apply_value(scenario, p.path, values[p.path], scale=p.scale)
    return validate_scenario(scenario)
