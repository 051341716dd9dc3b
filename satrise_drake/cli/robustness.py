"""``satrise-drake robustness``: every controller on a matrix of perturbed cases."""

from __future__ import annotations

from satrise_drake.cli.common import info, max_duration, out_option, quiet
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.robustness import write_robustness
from satrise_drake.runs.robustness import load_cases, robustness


def add_parser(commands):
    command = commands.add_parser("robustness",
                                  help="every controller on a matrix of perturbed cases")
    command.add_argument("--cases", metavar="FILE",
                         help="a case list YAML (default: the shipped models/robustness.cases.yaml)")
    command.add_argument("--scenario", metavar="NAME_OR_FILE",
                         help="the base scenario of every case (default: the case file's "
                              "'base'); a case that does not fit it is reported, not run")
    out_option(command)
    max_duration(command)
    quiet(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    cases = load_cases(args.cases, base=args.scenario)

    def progress(case, controller):
        if not args.quiet:
            info(f"{case}: {controller}")

    with output_lock(out):
        results = robustness(cases, progress=progress)
        write_robustness(results, out)
    failed = [f"{r.case.name}/{name}" for r in results for name, run_ in r.runs.items()
              if not run_.summary.all_finite]
    for result in results:
        print(f"{result.case.name}: best {result.best()}")
        for name, reason in result.refused.items():
            info(f"{result.case.name}: {name} refused: {reason}")
    if failed:
        info(f"error: runs that did not complete: {', '.join(failed)}")
        return 1
    return 0
