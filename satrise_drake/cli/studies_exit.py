"""The exit of a study: 130 if interrupted, 1 if a run did not finish, else 0."""

from __future__ import annotations

from satrise_drake.cli.common import info


def study_exit(what: str, rows: list[dict], missing: int, reason: str, path) -> int:
    """The exit code of a study that wrote ``path``, with one line on stderr for the first
    two cases."""
    failed = sum(r.get("status") != "ok" for r in rows)
    if missing:
        info(f"error: {what} {reason}: {missing} runs did not finish; wrote the {len(rows)} "
             f"that did to {path}")
        return 130 if reason == "interrupted" else 1
    if failed:
        info(f"error: {failed} of {len(rows)} runs did not finish ok (their rows say why); "
             f"wrote {path}")
        return 1
    return 0
