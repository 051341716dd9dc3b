"""``satrise-drake screenshot``: an exported page rendered to PNG in headless Chromium."""

from __future__ import annotations

from satrise_drake.cli.common import finite_float, positive_float, window_size
from satrise_drake.outputs.browser import screenshot_html


def add_parser(commands):
    command = commands.add_parser(
        "screenshot", help="render an exported HTML file to PNG in headless Chromium")
    command.add_argument("html", metavar="FILE", help="the HTML file")
    command.add_argument("--out", required=True, metavar="PNG", help="the PNG to write")
    command.add_argument("--at", type=finite_float, default=1.0, metavar="S",
                         help="seconds of animation to play before the picture (default 1)")
    command.add_argument("--size", type=window_size, default=(1000, 700), metavar="WxH",
                         help="the browser window in pixels (default 1000x700; a tall window "
                              "takes a whole page)")
    command.add_argument("--timeout", type=positive_float, default=None, metavar="S",
                         help="how long Chromium may take [s] (default: 60 and 3 per MB of "
                              "the page: a published arm's meshes and a long recording take "
                              "longer)")
    return command


def run(args) -> int:
    print(screenshot_html(args.html, args.out, at_s=args.at, size=args.size,
                          timeout_s=args.timeout))
    return 0
