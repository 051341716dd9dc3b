"""``satrise-drake urdf``: the URDF of a planar two-link arm from ``(p1, p2, p3)`` or from its
links."""

from __future__ import annotations

from satrise_drake.assembly.planar_arm import FROM_P_DEFAULTS, PlanarTwoLinkArm, planar_arm_urdf
from satrise_drake.cli.common import info
from satrise_drake.outputs.files import atomic_write_text, check_output_file


def add_parser(commands):
    command = commands.add_parser(
        "urdf", help="write the URDF of a planar two-link arm given by (p1, p2, p3) or by its "
                     "links")
    command.add_argument("--p", nargs=3, type=float, metavar=("P1", "P2", "P3"),
                         help="the lumped inertias of M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], "
                              "[p2 + p3 c2, p2]] [kg m^2]; the links follow from --l1, --l2, "
                              "--m1, --m2, --lc1")
    for name, what in (("l1", "link 1's length [m]"),
                       ("l2", "link 2's length [m], visuals only"),
                       ("m1", "link 1's mass [kg]"), ("m2", "link 2's mass [kg]"),
                       ("lc1", "link 1's centre of mass from joint 1 [m]")):
        command.add_argument(f"--{name}", type=float, metavar="X",
                             help=f"with --p: {what} (default {FROM_P_DEFAULTS[name]:g}, the "
                                  "shipped arm's)")
    for option, what in (("--masses", ("the links' masses [kg] (with --lengths, --com, "
                                       "--inertias)")),
                         ("--lengths", "the links' lengths [m]"),
                         ("--com", ("each link's centre of mass from its joint, along the "
                                    "link [m]")),
                         ("--inertias", ("each link's inertia about its centre of mass and "
                                         "the joint axis [kg m^2]"))):
        command.add_argument(option, nargs=2, type=float, metavar=("X1", "X2"),
                             help=what)
    for link in (1, 2):
        command.add_argument(f"--moments{link}", nargs=2, type=float,
                             metavar=("IXX", "IYY"),
                             help=f"link {link}'s other principal moments about its centre of "
                                  "mass, along and across the link [kg m^2] (default: a flat "
                                  "link's, 0.10 and 0.95 times its inertia about z)")
    command.add_argument("--effort-limits", nargs=2, type=float, default=None,
                         metavar=("TAU1", "TAU2"),
                         help="each joint's <limit effort> [N m], the default torque limits "
                              "of a scenario of the arm (default: none; the scenario states "
                              "its torque_limits_nm)")
    command.add_argument("--name", default="planar_two_link_arm", help="the robot's name")
    command.add_argument("--out", required=True, metavar="FILE.urdf", help="the URDF to write")
    return command


def planar_arm(args) -> PlanarTwoLinkArm:
    """The arm the options describe: by ``--p`` or by its links."""
    links = {"--masses": args.masses, "--lengths": args.lengths, "--com": args.com,
             "--inertias": args.inertias}
    convention = {name: getattr(args, name) for name in FROM_P_DEFAULTS
                  if getattr(args, name) is not None}
    moments = {"I1_xx_yy": args.moments1, "I2_xx_yy": args.moments2}
    if args.p is not None:
        given = [option for option, value in links.items() if value is not None]
        if given:
            raise ValueError(f"{given[0]} describes the links, --p the lumped inertias: give "
                             "one (with --p, the links follow from --l1, --l2, --m1, --m2, "
                             "--lc1)")
        return PlanarTwoLinkArm.from_p(*args.p, **convention, **moments)
    if convention:
        raise ValueError(f"--{min(convention)} goes with --p; with --masses, --lengths, --com "
                         "and --inertias the links are given whole")
    missing = [option for option, value in links.items() if value is None]
    if len(missing) == len(links):
        raise ValueError("give --p P1 P2 P3, or the links: --masses, --lengths, --com and "
                         "--inertias")
    if missing:
        raise ValueError(f"the links need {', '.join(missing)} too (or give --p P1 P2 P3)")
    (m1, m2), (l1, l2), (lc1, lc2), (i1, i2) = links.values()
    return PlanarTwoLinkArm(m1=m1, m2=m2, l1=l1, l2=l2, lc1=lc1, lc2=lc2, I1=i1, I2=i2,
                            **moments)


def run(args) -> int:
    out = check_output_file(args.out, "URDF file")
    if not out.endswith(".urdf"):
        raise ValueError(f"URDF file {out!r} must end in .urdf (Drake's parser reads a model "
                         "by its extension)")
    arm = planar_arm(args)
    atomic_write_text(out, planar_arm_urdf(arm, name=args.name,
                                           effort_limits_nm=args.effort_limits))
    print("\n".join(arm.describe()))
    info(f"wrote {out}")
    return 0
