"""Shared test helpers (tests/ is on sys.path under pytest)."""

import importlib
import os

import pytest

from satrise_drake.cli import main

# The keys summary.json must have, exactly (docs/getting-started.md, "Scenarios").
SUMMARY_KEYS = {
    "controller", "scenario", "duration_s", "steady_state_from_s", "rms_error_deg",
    "rms_torque_nm", "max_abs_torque_nm", "final_abs_error_deg", "sign_switch_events",
    "wall_time_s", "real_time_factor", "all_finite", "max_abs_control", "limits_crossed",
    "joint_names", "model_notes", "integration", "saturated_fraction",
}
# The paper's gains (section VI) as a scenario file's block, with one gain replaced by
# ``paper_gains(name=[...])``.
PAPER_GAINS = {"alpha1": [6.2, 6.0], "alpha2": [8.0, 11.0], "alpha3": [45.0, 45.0],
               "gamma1": [52.0, 13.0], "gamma2": [22.0, 19.0], "beta": [3.8, 3.8]}


def paper_gains(**changes) -> str:
    """``controllers: {saturated-rise: {gains: ...}}`` of the paper's gains (YAML text)."""
    gains = {**PAPER_GAINS, **changes}
    return ("controllers:\n  saturated-rise:\n    gains: {"
            + ", ".join(f"{name}: {values}" for name, values in gains.items()) + "}\n")


def fixed(system, x, xd, desired_acceleration=None):
    """A default Context of a controller with its inputs fixed."""
    context = system.CreateDefaultContext()
    system.get_estimated_state_input_port().FixValue(context, x)
    system.get_desired_state_input_port().FixValue(context, xd)
    if desired_acceleration is not None:
        system.GetInputPort("desired_acceleration").FixValue(context, desired_acceleration)
    return context


def run_cli(args):
    """main()'s exit code, whether it returns it or argparse exits with it."""
    try:
        return main(args)
    except SystemExit as exit_:
        return exit_.code


def chain_urdf(n, length=0.3, mass=1.0, effort=20.0):
    """A planar chain of n uniform links with vertical joint axes, one actuator each, its
    effort limit ``effort / (i + 1)`` N m."""
    parts = ["<robot name='chain'><link name='world'/>"]
    parent = "world"
    for i in range(n):
        izz = mass * length ** 2 / 12
        parts.append(
            f"<link name='l{i}'><inertial><origin xyz='{length / 2} 0 0'/><mass value='{mass}'/>"
            f"<inertia ixx='0.001' iyy='{izz}' izz='{izz}' ixy='0' ixz='0' iyz='0'/></inertial></link>"
            f"<joint name='j{i}' type='continuous'><parent link='{parent}'/><child link='l{i}'/>"
            f"<origin xyz='{length if i else 0} 0 0'/><axis xyz='0 0 1'/>"
            f"<limit effort='{effort / (i + 1):g}'/></joint>"
            f"<transmission type='SimpleTransmission' name='t{i}'><actuator name='a{i}'/>"
            f"<joint name='j{i}'/><mechanicalReduction>1</mechanicalReduction></transmission>")
        parent = f"l{i}"
    parts.append("</robot>")
    return "".join(parts)


def require(module: str):
    """The test extra ``module``: skipped where it is not installed, but a failure in CI
    (``$CI`` set, as ``.ci/run`` does), where a missing extra is a broken install."""
    if os.environ.get("CI"):
        return importlib.import_module(module)
    return pytest.importorskip(module)


class WorkStarted(AssertionError):
    """Raised by ``forbid_work`` where a refused command would have started its work."""


def forbid_work(monkeypatch):
    """Makes the start of any work fail the test: a run (``Runner.run``) or a Dask cluster
    (``LocalCluster``, ``Client``). A refusal before the work then shows as the refusal;
    one after it as this error (no timing involved)."""
    from satrise_drake.runs.simulate import Runner

    def started(*args, **kwargs):
        raise WorkStarted("the command started its work before refusing")

    monkeypatch.setattr(Runner, "run", started)
    try:
        import distributed
    except ImportError:
        return
    monkeypatch.setattr(distributed, "LocalCluster", started)
    monkeypatch.setattr(distributed, "Client", started)


def published_robots() -> str:
    """The ``robots`` folder of the example-robot-data package (the test extra): skipped
    where it is not installed, a failure in CI (as ``require``)."""
    from satrise_drake.assembly.arm import installed_packages

    folder = installed_packages().get("example-robot-data")
    if folder is None:
        message = ("example-robot-data is not installed (pip install 'satrise-drake[test]'; "
                   "its files go under site-packages/cmeel.prefix/share/example-robot-data)")
        if os.environ.get("CI"):
            raise AssertionError(message)
        pytest.skip(message)
    return os.path.join(folder, "robots")


# ----- the driver's messages, as a test writes and reads them (Drake's Python classes) -----


def iiwa_status_bytes(utime, position, velocity, torque_commanded=None, torque_measured=None):
    """An lcmt_iiwa_status as a robot sends it (Drake's message class, filled by hand: the
    test's own oracle, independent of the package's systems)."""
    from drake import lcmt_iiwa_status

    n = len(position)
    zeros = [0.0] * n
    message = lcmt_iiwa_status()
    message.utime, message.num_joints = int(utime), n
    message.joint_position_measured = [float(v) for v in position]
    message.joint_position_commanded = message.joint_position_ipo = zeros
    message.joint_velocity_estimated = [float(v) for v in velocity]
    message.joint_torque_commanded = list(torque_commanded if torque_commanded is not None
                                          else zeros)
    message.joint_torque_measured = list(torque_measured if torque_measured is not None
                                         else zeros)
    message.joint_torque_external = zeros
    return message.encode()


def iiwa_status_of(data):
    from drake import lcmt_iiwa_status

    return lcmt_iiwa_status.decode(data)


def iiwa_command_of(data):
    """``(utime, torques)`` of an lcmt_iiwa_command's bytes."""
    import numpy as np
    from drake import lcmt_iiwa_command

    message = lcmt_iiwa_command.decode(data)
    return int(message.utime), np.array(message.joint_torque, dtype=float)


def iiwa_command_bytes(utime, torques, positions=None):
    from drake import lcmt_iiwa_command

    message = lcmt_iiwa_command()
    message.utime = int(utime)
    message.num_joints = 0 if positions is None else len(positions)
    message.joint_position = [] if positions is None else [float(v) for v in positions]
    message.num_torques = len(torques)
    message.joint_torque = [float(v) for v in torques]
    return message.encode()
