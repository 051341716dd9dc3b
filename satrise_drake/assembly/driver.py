"""The arm's driver, as a scenario states it (its ``driver:`` section): which messages it
speaks, whether it compensates gravity itself, how often it reports, and the lab's other
settings, each defined here once.

The fields follow Drake's ``IiwaDriver`` config (``pydrake.manipulation.IiwaDriver``:
``control_mode``, ``lcm_status_period``), applied where the robot side and
the controller side are built (``satrise_drake.lab``), as Drake's ``ApplyDriverConfigs``
applies ``IiwaDriver`` in ``examples/hardware_sim``. The law commands torques, so the one
control mode is ``torque_only``. In that mode Drake's ``SimIiwaDriver`` adds its own
gravity compensation (``InverseDynamics`` in ``kGravityCompensation`` mode) to every torque
command, as the iiwa's and the Franka's torque interfaces do: a command is the torque *on
top of* gravity. ``gravity_compensation`` says so, and the controller's own ``g_hat(q)``
(the scenario's ``gravity_feedforward``) is then left out, not counted twice.
"""

# No ``from __future__ import annotations``: Drake's YAML loader reads the fields' types.
import math
from dataclasses import dataclass

# LCM over UDP multicast that stays on this machine (ttl=0).
DEFAULT_LCM_URL = "udpm://239.241.129.92:20185?ttl=0"
# Each driver's messages and its channels (Drake's: IIWA_STATUS / IIWA_COMMAND in
# hardware_sim and drake-iiwa-driver; PANDA_STATUS / PANDA_COMMAND in drake-franka-driver).
MESSAGES = {"iiwa": ("IIWA_STATUS", "IIWA_COMMAND"), "panda": ("PANDA_STATUS", "PANDA_COMMAND")}
CONTROL_MODES = ("torque_only",)
# A stop's zero-torque command goes out this many times, this far apart [s]: a UDP datagram
# can be lost, and on this machine's multicast a burst of datagrams sent back to back lost
# all but a few (16 of 200 across processes, all but the first within one).
STOP_REPEATS = 3
STOP_SPACING_S = 0.002
# How long the first status may take to come [s] (a robot starting up).
STARTUP_TIMEOUT_S = 30.0
# The longest status period a driver may have [s] (a driver reports many times a second).
MAX_STATUS_PERIOD_S = 1.0
# Before the first command the measured pose is within this of the run's start [deg].
START_TOLERANCE_DEG = 2.0


@dataclass
class DriverConfig:
    """The scenario's ``driver:`` section (see the module docstring)."""

    # The driver's messages: "iiwa" (Drake's lcmt_iiwa_status / lcmt_iiwa_command: Drake's
    # IiwaDriver, drake-iiwa-driver) or "panda" (lcmt_panda_*: drake-franka-driver).
    messages: str = "iiwa"
    # Drake's IiwaDriver.control_mode; torque commands only.
    control_mode: str = "torque_only"
    # The driver adds its own g(q) to every torque command (Drake's SimIiwaDriver in
    # torque_only mode and the real torque interfaces do); the controller then sends none.
    gravity_compensation: bool = True
    # The driver's status period [s] (Drake's lcm_status_period: 0.005 for an iiwa behind
    # Drake's driver); 0: the scenario's control period. A multiple of the control period:
    # the law samples that many times per status.
    lcm_status_period: float = 0.0
    # The robot applies zero torque (on top of its gravity compensation) after this many
    # status periods without a command.
    hold_off_periods: int = 5
    # The controller stops (zero torque) after this many status periods without a status.
    watchdog_periods: int = 20

    def channels(self) -> tuple[str, str]:
        """The default ``(status, command)`` channels of these messages."""
        return MESSAGES[self.messages]

    def status_period_s(self, control_period_s: float) -> float:
        """The status period for a scenario sampled every ``control_period_s``."""
        return self.lcm_status_period or control_period_s

    def controller_gravity(self, gravity_feedforward: bool) -> bool:
        """Whether the controller adds its own ``g_hat(q)``: the scenario asks for gravity
        feedforward and the driver does not compensate gravity itself."""
        return gravity_feedforward and not self.gravity_compensation


def check_driven(driver: DriverConfig, control_period_s: float) -> float:
    """The status period of a driven run (``robot``, ``drive``) of a scenario sampled every
    ``control_period_s``.

    Raises:
        ValueError: one line: a continuous scenario, or a period no driver has.
    """
    if control_period_s <= 0:
        raise ValueError("a driven run needs a control period: set the scenario's "
                         "'control_period_s' (0.001 for 1 kHz)")
    period = driver.status_period_s(control_period_s)
    if period > MAX_STATUS_PERIOD_S:
        raise ValueError(f"a driver's status period is at most {MAX_STATUS_PERIOD_S:g} s; got "
                         f"{period:g} s (control_period_s or driver.lcm_status_period)")
    return period


def check_driver(driver: DriverConfig, control_period_s: float) -> None:
    """One line for a driver section that does not fit the scenario.

    Raises:
        ValueError: naming the field.
    """
    if driver.messages not in MESSAGES:
        raise ValueError(f"driver.messages must be one of {', '.join(MESSAGES)}; got "
                         f"{driver.messages!r}")
    if driver.control_mode not in CONTROL_MODES:
        raise ValueError(f"driver.control_mode must be 'torque_only' (the law commands "
                         f"torques); got {driver.control_mode!r}")
    period = driver.lcm_status_period
    if not (math.isfinite(period) and period >= 0):
        raise ValueError(f"driver.lcm_status_period must be 0 or a positive period [s]; got "
                         f"{period}")
    if period and control_period_s > 0:
        ratio = period / control_period_s
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(f"driver.lcm_status_period ({period:g} s) must be a whole multiple "
                             f"of control_period_s ({control_period_s:g} s)")
    for name in ("hold_off_periods", "watchdog_periods"):
        value = getattr(driver, name)
        if not (isinstance(value, int) and 1 <= value <= 100000):
            raise ValueError(f"driver.{name} must be a whole number of periods in [1, 100000]; "
                             f"got {value!r}")
