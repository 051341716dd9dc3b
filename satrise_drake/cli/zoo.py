"""``satrise-drake zoo``: the published arms designed and run, their table regenerated."""

from __future__ import annotations

import platform

from satrise_drake.cli.common import RunCounter, info, out_option, positive_float, quiet
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.zoo import write_zoo
from satrise_drake.studies.zoo import (
    CONTINUOUS_RMS_DEG,
    SAMPLED_RMS_DEG,
    ZOO,
    run_zoo,
)


def add_parser(commands):
    command = commands.add_parser(
        "zoo", help="every published arm of the zoo: design, then a continuous and a 1 kHz "
                    "run, into one table")
    command.add_argument("--arms", nargs="+", choices=ZOO, default=list(ZOO), metavar="ARM",
                         help=f"the arms (default all: {', '.join(ZOO)})")
    command.add_argument("--duration", type=positive_float, default=None, metavar="S",
                         help="simulated time per run [s] (default: each scenario's)")
    command.add_argument("--margin-points", type=int, default=3,
                         help="operating points of each design's margins check (default 3)")
    out_option(command)
    quiet(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    if not 0 <= args.margin_points <= 100:
        raise ValueError(f"--margin-points must be a whole number from 0 to 100; got "
                         f"{args.margin_points}")
    targets = {"continuous_rms_deg": CONTINUOUS_RMS_DEG, "sampled_rms_deg": SAMPLED_RMS_DEG}
    with output_lock(out):
        rows = run_zoo(args.arms, margin_points=args.margin_points, duration_s=args.duration,
                       progress=None if args.quiet else RunCounter("arms"))
        machine = f"{platform.machine()} {platform.processor() or ''}".strip()
        path = write_zoo(rows, out, targets=targets, machine=machine)
    met = sum(row.meets for row in rows)
    for row in rows:
        print(f"{row.arm}: {'meets' if row.meets else '; '.join(row.status)}")
    info(f"{met} of {len(rows)} arms meet the figures; wrote {path}")
    return 0 if met == len(rows) else 1
