"""A planar two-link arm given by its links or by its lumped parameters ``(p1, p2, p3)``,
and the URDF that expresses it.

The paper's authors write the arm of section VI as
``M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]`` (``c2 = cos q2``) with

    p1 = I1 + m1 lc1^2 + I2 + m2 (l1^2 + lc2^2)
    p2 = I2 + m2 lc2^2
    p3 = m2 l1 lc2

(``mi`` the link masses, ``l1`` link 1's length, ``lci`` the distance from joint ``i`` to the
link's centre of mass along the link, ``Ii`` the link's rotational inertia about its centre of
mass and the vertical joint axis). Three numbers fix the dynamics; a URDF needs seven (and
``l2``, which only the visuals use), so ``PlanarTwoLinkArm.from_p`` takes ``l1, m1, m2, lc1``
as a convention (by default those of ``models/two_link_arm.urdf``) and derives the rest. ``planar_arm_urdf`` writes the arm in the
shipped URDF's form: a horizontal plane, vertical joint axes, continuous joints, one actuator
each, links ``link1``/``link2`` and joints ``joint1``/``joint2``.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.arm import TwoLinkParameters, lumped_parameters
from satrise_drake.systems.per_joint import describe

# The convention of from_p: the shipped arm's link 1 length, masses and link 1 centre of mass
# (models/two_link_arm.urdf), so from_p(1.05, 0.09, 0.01) is that arm. l2 only sizes the
# visuals (link 2's tip, where a payload sits).
FROM_P_DEFAULTS = {"l1": 0.4, "l2": 0.35, "m1": 4.0, "m2": 2.5, "lc1": 0.15}

# The other two principal moments when only Izz is given, as fractions of Izz: those of a flat
# link lying in the plane of motion, long along x (a thin plate has Ixx + Iyy = Izz exactly;
# these exceed it by 5 %, a plate with some thickness, so the triangle inequality holds with a
# margin that rounding cannot take away). The motion, about z only, never excites them.
PLATE_XX, PLATE_YY = 0.10, 0.95

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")


# The largest value of each kind a planar arm may have: beyond, nothing is an arm, and the
# derived inertias (squares of lengths times masses) leave the range of a double's sums.
PHYSICAL_MAXIMA = {"mass": 1e4, "length": 100.0, "inertia": 1e6}


def _number(name: str, value, *, positive: bool = False, what: str = "",
            kind: str = "inertia") -> float:
    """``value`` as a float, refused unless a finite real number (> 0 with ``positive``, else
    >= 0) no larger than ``PHYSICAL_MAXIMA[kind]``."""
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ValueError(f"planar arm '{name}' must be a number; got {describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"planar arm '{name}' must be finite; got {value}")
    if value < 0 or (positive and value == 0):
        bound = "positive" if positive else ">= 0"
        raise ValueError(f"planar arm '{name}' must be {bound}{what}; got {value:g}")
    if value > PHYSICAL_MAXIMA[kind]:
        raise ValueError(f"planar arm '{name}' must be at most {PHYSICAL_MAXIMA[kind]:g}{what}; "
                         f"got {value:g}")
    return value


def _tidy(value: float) -> float:
    """``value`` to 15 significant digits: a derived number without the last digit of its
    rounding error (0.47, not 0.4700000000000001), changed by less than that error."""
    return float(f"{value:.15g}")


def _moments(name: str, value, izz: float) -> tuple[float, float] | None:
    """``(Ixx, Iyy)`` checked: positive, and with ``Izz`` inside the triangle inequality."""
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"planar arm '{name}' must be two numbers (Ixx, Iyy); got {describe(value)}")
    ixx, iyy = (_number(f"{name}[{k}]", v, positive=True, what=" (a moment of inertia)")
                for k, v in enumerate(value))
    link = name[1]
    moments = {"Ixx": ixx, "Iyy": iyy, "Izz": izz}
    for axis, moment in moments.items():
        others = [m for a, m in moments.items() if a != axis]
        if moment > sum(others):
            rest = " + ".join(a for a in moments if a != axis)
            raise ValueError(
                f"planar arm link {link}'s principal moments (Ixx, Iyy, Izz) = ({ixx:g}, "
                f"{iyy:g}, {izz:g}) kg m^2 break the triangle inequality ({axis} = {moment:g} "
                f"> {rest} = {sum(others):g}), which every rigid body satisfies and Drake's "
                f"SpatialInertia checks: give '{name}' (Ixx, Iyy) with each of the three at "
                "most the sum of the other two")
    return ixx, iyy


@dataclass(frozen=True)
class PlanarTwoLinkArm:
    """A planar two-link arm moving in a horizontal plane (the arm of section VI).

    Args:
        m1, m2: the links' masses [kg] (> 0).
        l1, l2: the links' lengths [m] (> 0): joint 1 to joint 2, joint 2 to link 2's tip.
            ``l2`` does not enter ``M(q)``; it sizes the visuals.
        lc1, lc2: each link's centre of mass, from its joint along the link [m] (>= 0).
        I1, I2: each link's rotational inertia about its centre of mass and the joint axis
            (z) [kg m^2] (> 0).
        I1_xx_yy, I2_xx_yy: optionally, the link's other two principal moments about its
            centre of mass, along the link (x) and across it in the plane (y) [kg m^2]. Each
            of the three moments must be at most the sum of the other two (the triangle
            inequality every rigid body satisfies, which Drake's ``SpatialInertia``
            checks). When omitted they are ``(0.10 Izz, 0.95 Izz)``: a flat link in the
            plane of motion, slightly thicker than a thin plate (``PLATE_XX``,
            ``PLATE_YY``). Rotating about z only, the arm never excites them.

    Raises:
        ValueError: one line naming the first bad field and why.
    """

    m1: float
    m2: float
    l1: float
    l2: float
    lc1: float
    lc2: float
    I1: float
    I2: float
    I1_xx_yy: tuple[float, float] | None = None
    I2_xx_yy: tuple[float, float] | None = None

    def __post_init__(self):
        units = {"mass": " (a mass in kg)", "length": " (a length in m)",
                 "inertia": " (an inertia in kg m^2)"}
        kinds = {"m1": "mass", "m2": "mass", "l1": "length", "l2": "length", "lc1": "length",
                 "lc2": "length", "I1": "inertia", "I2": "inertia"}
        for name, kind in kinds.items():
            value = _number(name, getattr(self, name), positive=not name.startswith("lc"),
                            what=units[kind], kind=kind)
            object.__setattr__(self, name, value)
        for name, izz in (("I1_xx_yy", self.I1), ("I2_xx_yy", self.I2)):
            object.__setattr__(self, name, _moments(name, getattr(self, name), izz))

    @classmethod
    def from_p(cls, p1: float, p2: float, p3: float, *, l1: float = FROM_P_DEFAULTS["l1"],
               l2: float = FROM_P_DEFAULTS["l2"], m1: float = FROM_P_DEFAULTS["m1"],
               m2: float = FROM_P_DEFAULTS["m2"], lc1: float = FROM_P_DEFAULTS["lc1"],
               I1_xx_yy=None, I2_xx_yy=None) -> PlanarTwoLinkArm:
        """The arm with lumped parameters ``(p1, p2, p3)`` [kg m^2], under the convention
        ``l1, l2, m1, m2, lc1`` (default ``FROM_P_DEFAULTS``: the shipped arm's, so
        ``from_p(1.05, 0.09, 0.01)`` is ``models/two_link_arm.urdf``).

        Inverting ``p3 = m2 l1 lc2``, ``p2 = I2 + m2 lc2^2`` and
        ``p1 = I1 + m1 lc1^2 + I2 + m2 (l1^2 + lc2^2)``::

            lc2 = p3 / (m2 l1)
            I2  = p2 - m2 lc2^2
            I1  = p1 - p2 - m2 l1^2 - m1 lc1^2

        Raises:
            ValueError: one line: a non-finite or negative value, or a convention that leaves
                a link with a non-positive inertia (the reason, and what to change).
        """
        p1 = _number("p1", p1, positive=True)
        p2 = _number("p2", p2, positive=True)
        p3 = _number("p3", p3, what=" (lc2 = p3/(m2 l1) is measured along link 2)")
        l1 = _number("l1", l1, positive=True, what=" (a length in m)", kind="length")
        m1 = _number("m1", m1, positive=True, what=" (a mass in kg)", kind="mass")
        m2 = _number("m2", m2, positive=True, what=" (a mass in kg)", kind="mass")
        lc1 = _number("lc1", lc1, what=" (a length in m)", kind="length")
        lc2 = _tidy(p3 / (m2 * l1))
        i2 = _tidy(p2 - m2 * lc2 ** 2)
        if not i2 > 0:
            raise ValueError(
                f"p2 = {p2:g} kg m^2 is not above m2 lc2^2 = {m2 * lc2 ** 2:g} kg m^2 (lc2 = "
                f"p3/(m2 l1) = {lc2:g} m), so link 2's inertia I2 = p2 - m2 lc2^2 would be "
                f"{i2:g}: a larger m2 or l1 gives a smaller lc2")
        i1 = _tidy(p1 - p2 - m2 * l1 ** 2 - m1 * lc1 ** 2)
        if not i1 > 0:
            raise ValueError(
                f"p1 - p2 = {p1 - p2:g} kg m^2 is not above m2 l1^2 + m1 lc1^2 = "
                f"{m2 * l1 ** 2 + m1 * lc1 ** 2:g} kg m^2, so link 1's inertia "
                f"I1 = p1 - p2 - m2 l1^2 - m1 lc1^2 would be {i1:g}: a smaller m2 or l1 "
                "(keeping p2 above m2 lc2^2), m1 or lc1 leaves room for it")
        return cls(m1=m1, m2=m2, l1=l1, l2=l2, lc1=lc1, lc2=lc2, I1=i1, I2=i2,
                   I1_xx_yy=I1_xx_yy, I2_xx_yy=I2_xx_yy)

    @property
    def parameters(self) -> TwoLinkParameters:
        """``(p1, p2, p3)`` (``lumped_parameters``), as ``two_link_parameters`` reads them
        from a loaded plant."""
        return lumped_parameters(self.m1, self.lc1, self.I1, self.m2, self.lc2, self.I2,
                                 self.l1)

    @property
    def p1(self) -> float:
        """``I1 + m1 lc1^2 + I2 + m2 (l1^2 + lc2^2)`` [kg m^2]."""
        return self.parameters.p1

    @property
    def p2(self) -> float:
        """``I2 + m2 lc2^2`` [kg m^2]."""
        return self.parameters.p2

    @property
    def p3(self) -> float:
        """``m2 l1 lc2`` [kg m^2]."""
        return self.parameters.p3

    def mass_matrix(self, q) -> np.ndarray:
        """The closed form ``M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]`` at
        ``q = (q1, q2)`` [rad] (``M`` does not depend on ``q1``)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (2,):
            raise ValueError(f"planar arm mass matrix needs q = (q1, q2); got {describe(q.tolist())}")
        return self.parameters.mass_matrix(q[1])

    def max_mass_matrix_norm(self) -> float:
        """``max_q ||M(q)||`` (spectral norm), the bound footnote 9 asks of ``M``."""
        return self.parameters.max_mass_matrix_norm()

    def principal_moments(self, link: int) -> tuple[float, float, float]:
        """``(Ixx, Iyy, Izz)`` of link 1 or 2 about its centre of mass [kg m^2]: the given
        ``Ii_xx_yy``, or the flat-link choice ``(PLATE_XX Izz, PLATE_YY Izz)``."""
        if link not in (1, 2):
            raise ValueError(f"a planar two-link arm has links 1 and 2; got {describe(link)}")
        izz = self.I1 if link == 1 else self.I2
        given = self.I1_xx_yy if link == 1 else self.I2_xx_yy
        if given is None:  # to 6 digits: inside the triangle inequality by 5 % still
            given = (float(f"{PLATE_XX * izz:.6g}"), float(f"{PLATE_YY * izz:.6g}"))
        ixx, iyy = given
        return ixx, iyy, izz

    def describe(self) -> list[str]:
        """Lines naming every number of the arm (what the command line prints)."""
        norm = self.max_mass_matrix_norm()
        return [
            f"p1 = {self.p1:.6g} kg m^2, p2 = {self.p2:.6g} kg m^2, p3 = {self.p3:.6g} kg m^2",
            f"max_q ||M(q)|| = {norm:.6g} kg m^2 (the bound on ||M|| of footnote 9)",
            (f"link 1: m1 = {self.m1:.6g} kg, l1 = {self.l1:.6g} m, lc1 = {self.lc1:.6g} m, "
             f"I1 = {self.I1:.6g} kg m^2"),
            (f"link 2: m2 = {self.m2:.6g} kg, l2 = {self.l2:.6g} m, lc2 = {self.lc2:.6g} m, "
             f"I2 = {self.I2:.6g} kg m^2"),
        ]


def _exact(value: float) -> str:
    """The shortest decimal that reads back as ``value`` exactly."""
    return repr(float(value))


def _size(value: float) -> str:
    return f"{value:.6g}"


def planar_arm_urdf(arm: PlanarTwoLinkArm, *, name: str = "planar_two_link_arm",
                    effort_limits_nm=None) -> str:
    """The URDF of ``arm``, in the form of ``models/two_link_arm.urdf``: links ``link1`` and
    ``link2`` along +x, continuous joints ``joint1`` and ``joint2`` about +z (a horizontal
    plane: gravity does no work), one transmission and actuator (``joint1_motor``,
    ``joint2_motor``) per joint, box and cylinder visuals sized from ``l1`` and ``l2``. Its
    first comment states ``p1, p2, p3`` and ``max_q ||M(q)||``. The inertial numbers are
    written exactly, so the plant Drake parses from it has ``arm``'s ``M(q)`` to rounding.
    Each joint's ``<limit effort>`` is ``effort_limits_nm`` if given (the torque limits a
    scenario of the arm then takes by default); without, the joints have none (Drake: no
    limit) and a scenario of the arm states its ``torque_limits_nm``.

    Raises:
        ValueError: ``name`` is not a plain identifier, or the limits are not two positive
            numbers.
    """
    if not isinstance(arm, PlanarTwoLinkArm):
        raise ValueError(f"planar_arm_urdf needs a PlanarTwoLinkArm; got {type(arm).__name__}")
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"the robot's name must be letters, digits, '_', '-' or '.'; "
                         f"got {describe(name)}")
    if effort_limits_nm is None:
        efforts, limits = None, ("", "")
        effort_note = ("no effort limit (a scenario of the arm\n  states its "
                       "torque_limits_nm)")
    else:
        efforts = np.asarray(effort_limits_nm, dtype=float)
        if efforts.shape != (2,) or not np.all(np.isfinite(efforts)) or np.any(efforts <= 0):
            raise ValueError(f"the effort limits must be two positive numbers [N m]; got "
                             f"{describe(effort_limits_nm)}")
        limits = tuple(f'\n    <limit effort="{_exact(e)}"/>' for e in efforts)
        effort_note = f"its effort limit\n  {_exact(efforts[0])} and {_exact(efforts[1])} N m"
    l1, l2 = arm.l1, arm.l2

    def inertial(link: int, mass: float, lc: float) -> str:
        ixx, iyy, izz = arm.principal_moments(link)
        return (f'    <inertial>\n      <origin xyz="{_exact(lc)} 0 0"/>\n'
                f'      <mass value="{_exact(mass)}"/>\n'
                f'      <inertia ixx="{_exact(ixx)}" ixy="0" ixz="0" iyy="{_exact(iyy)}" '
                f'iyz="0" izz="{_exact(izz)}"/>\n    </inertial>')

    def box(x: float, z: float, size: tuple[float, float, float], material: str) -> str:
        return (f'    <visual>\n      <origin xyz="{_size(x)} 0 {_size(z)}"/>\n'
                f'      <geometry><box size="{" ".join(_size(s) for s in size)}"/></geometry>\n'
                f'      <material name="{material}"/>\n    </visual>')

    def cylinder(z: float, radius: float, length: float, material: str) -> str:
        return (f'    <visual>\n      <origin xyz="0 0 {_size(z)}"/>\n'
                f'      <geometry><cylinder radius="{_size(radius)}" '
                f'length="{_size(length)}"/></geometry>\n'
                f'      <material name="{material}"/>\n    </visual>')

    transmissions = "\n".join(
        f'  <transmission type="SimpleTransmission" name="joint{i}_transmission">\n'
        f'    <actuator name="joint{i}_motor"/>\n    <joint name="joint{i}"/>\n'
        f'    <mechanicalReduction>1</mechanicalReduction>\n  </transmission>' for i in (1, 2))
    return f"""<?xml version="1.0"?>
<!--
  A planar two-link arm moving in a horizontal plane, written by satrise-drake
  (PlanarTwoLinkArm, planar_arm_urdf).

  Both joint axes are vertical (+z), so gravity (-z) does no work. Links point along +x.
  In the closed form M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]
      p1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2 = {arm.p1:.12g} kg m^2
      p2 = m2 lc2^2 + I2                         = {arm.p2:.12g} kg m^2
      p3 = m2 l1 lc2                             = {arm.p3:.12g} kg m^2
  and max_q ||M(q)|| = {arm.max_mass_matrix_norm():.6g} kg m^2 (the bound footnote 9 needs).
  Link 1: m1 = {arm.m1:.12g} kg, l1 = {l1:.12g} m, lc1 = {arm.lc1:.12g} m, I1 = {arm.I1:.12g} kg m^2
  Link 2: m2 = {arm.m2:.12g} kg, l2 = {l2:.12g} m, lc2 = {arm.lc2:.12g} m, I2 = {arm.I2:.12g} kg m^2
  (Ii about the link's centre of mass and the joint axis; lci from the joint along the link.)
  The joints are continuous (no position limits); each has an actuator, {effort_note}.
-->
<robot name="{name}">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link1_blue"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="link2_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="motor_dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="world"/>

  <link name="base">
{cylinder(-0.15 * l1, 0.225 * l1, 0.2 * l1, "base_grey")}
  </link>
  <joint name="base_weld" type="fixed">
    <parent link="world"/>
    <child link="base"/>
  </joint>

  <link name="link1">
{inertial(1, arm.m1, arm.lc1)}
{box(l1 / 2, 0.0, (l1, 0.15 * l1, 0.075 * l1), "link1_blue")}
{cylinder(0.0, 0.175 * l1, 0.125 * l1, "motor_dark")}
  </link>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>{limits[0]}
  </joint>

  <link name="link2">
{inertial(2, arm.m2, arm.lc2)}
{box(l2 / 2, 0.1 * l1, (l2, 0.14 * l2, 0.07 * l2), "link2_orange")}
{cylinder(0.05 * l1, 0.125 * l1, 0.1 * l1, "motor_dark")}
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="{_exact(l1)} 0 0"/>
    <axis xyz="0 0 1"/>{limits[1]}
  </joint>

{transmissions}
</robot>
"""

