"""The lab: the law driving a robot over its driver's LCM messages in wall-clock time, and a
robot to drive, each side built from Drake's own driver systems (``docs/lab.md``).

One room, one concern per module:

- ``messages``: the driver's messages (Drake's iiwa and Panda types and driver systems) and
  the gate every datagram passes before those systems see it; the LCM inbox.
- ``guard``: the robot's command logic (hold-off, clamp at the actuators' limits, fresh or
  stale), a pure function of its inputs and Context.
- ``robot_side`` / ``controller_side``: the two diagrams.
- ``robot``: the robot run (a driver's tick loop); ``drive``: the controller run (paced by
  the statuses; the safe start and the safe end); ``sampler``: one sample per status,
  shared by ``drive``, ``replay`` and ``lockstep``.
- ``lcm_log``: reading an LCM log with its time stamps; ``realtime``: what a wall-clock loop
  needs of the interpreter.

The driver's settings are the scenario's (``assembly.driver.DriverConfig``, its ``driver:``
section, as Drake's ``IiwaDriver`` config is part of a ``hardware_sim`` scenario); every
default of the lab is defined there once.
"""
