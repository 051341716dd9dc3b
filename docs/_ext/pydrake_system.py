"""Sphinx directive ``pydrake_system``: a Drake system's port diagram, drawn as inline SVG.

The systems' class docstrings open with the block Drake's own documentation uses::

    .. pydrake_system::

        name: SaturatedRiseController
        input_ports:
        - estimated_state
        - desired_state
        output_ports:
        - control

Drake renders these blocks with an extension that is not shipped in its wheel; this one
draws the same picture (a box with the system's name, input ports on the left, output
ports on the right, an arrow per port) as an SVG in HTML and as a literal block elsewhere.
"""

from __future__ import annotations

from html import escape

import yaml

# Layout in SVG user units (about pixels at 100 % zoom).
_ROW = 26            # height per port row
_CHAR = 7.4          # width of one character of the 13 px monospace port labels
_ARROW = 34          # length of a port's arrow outside the box
_PAD = 14


def parse_block(text: str) -> tuple[str, list[str], list[str]]:
    """The name, input and output ports of a ``pydrake_system`` block (YAML)."""
    data = yaml.safe_load(text) or {}
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        raise ValueError("a pydrake_system block needs a YAML mapping with a 'name'")
    unknown = set(data) - {"name", "input_ports", "output_ports"}
    if unknown:
        raise ValueError(f"pydrake_system block of {data['name']}: unknown keys "
                         f"{sorted(unknown)}")
    ports = []
    for key in ("input_ports", "output_ports"):
        value = data.get(key) or []
        if not isinstance(value, list) or not all(isinstance(p, str) for p in value):
            raise ValueError(f"pydrake_system block of {data['name']}: '{key}' must be a "
                             "list of port names")
        ports.append(value)
    return data["name"], ports[0], ports[1]


def render_svg(name: str, inputs: list[str], outputs: list[str]) -> str:
    """The port diagram as a standalone ``<svg>`` element."""
    rows = max(len(inputs), len(outputs), 1)
    label_in = max((len(p) for p in inputs), default=0) * _CHAR
    label_out = max((len(p) for p in outputs), default=0) * _CHAR
    box_w = max(len(name) * 8.2 + 2 * _PAD, label_in + label_out + 3 * _PAD)
    box_h = rows * _ROW + 2 * _PAD + 18
    left = _ARROW + 6 if inputs else 6
    width = left + box_w + (_ARROW + 6 if outputs else 6)
    height = box_h + 12
    top = 6
    parts = [
        (f'<svg xmlns="http://www.w3.org/2000/svg" class="pydrake-system" role="img" '
        f'width="{width:.0f}" height="{height:.0f}" viewBox="0 0 {width:.0f} {height:.0f}" '
        f'aria-label="{escape(name)}: inputs {escape(", ".join(inputs)) or "none"}; '
        f'outputs {escape(", ".join(outputs)) or "none"}">'),
        ('<defs><marker id="pds-arrow" viewBox="0 0 10 10" refX="9" refY="5" '
        'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
        '<path d="M 0 0 L 10 5 L 0 10 z" fill="currentColor"/></marker></defs>'),
        (f'<rect x="{left:.1f}" y="{top}" width="{box_w:.1f}" height="{box_h:.1f}" rx="6" '
        'fill="none" stroke="currentColor" stroke-width="1.5"/>'),
        (f'<text x="{left + box_w / 2:.1f}" y="{top + _PAD + 12}" text-anchor="middle" '
        f'font-family="sans-serif" font-weight="bold" font-size="14" '
        f'fill="currentColor">{escape(name)}</text>'),
    ]

    def row_y(i: int, count: int) -> float:
        # Ports of a side spread over the rows below the title, centred.
        first = top + _PAD + 18 + (rows - count) * _ROW / 2
        return first + (i + 0.5) * _ROW

    for i, port in enumerate(inputs):
        y = row_y(i, len(inputs))
        parts.append(f'<line x1="{left - _ARROW:.1f}" y1="{y:.1f}" x2="{left:.1f}" '
                     f'y2="{y:.1f}" stroke="currentColor" marker-end="url(#pds-arrow)"/>')
        parts.append(f'<text x="{left + 8:.1f}" y="{y + 4:.1f}" font-family="monospace" '
                     f'font-size="13" fill="currentColor">{escape(port)}</text>')
    for i, port in enumerate(outputs):
        y = row_y(i, len(outputs))
        right = left + box_w
        parts.append(f'<line x1="{right:.1f}" y1="{y:.1f}" x2="{right + _ARROW:.1f}" '
                     f'y2="{y:.1f}" stroke="currentColor" marker-end="url(#pds-arrow)"/>')
        parts.append(f'<text x="{right - 8:.1f}" y="{y + 4:.1f}" text-anchor="end" '
                     f'font-family="monospace" font-size="13" '
                     f'fill="currentColor">{escape(port)}</text>')
    parts.append("</svg>")
    return "".join(parts)


def render_text(name: str, inputs: list[str], outputs: list[str]) -> str:
    """The port diagram as text, for builders other than HTML."""
    lines = [f"{name}"]
    lines += [f"  -> {p}" for p in inputs]
    lines += [f"  {p} ->" for p in outputs]
    return "\n".join(lines)


def setup(app):
    # docutils only here: the drawing above is used (and tested) without Sphinx.
    from docutils import nodes
    from docutils.parsers.rst import Directive

    class PydrakeSystemDirective(Directive):
        has_content = True

        def run(self):
            try:
                name, inputs, outputs = parse_block("\n".join(self.content))
            except (ValueError, yaml.YAMLError) as error:
                raise self.error(str(error)) from None
            # Raw nodes reach only the builders of their format: HTML gets the SVG, text the
            # plain form.
            svg = render_svg(name, inputs, outputs)
            return [nodes.raw("", f'<div class="pydrake-system-diagram">{svg}</div>',
                              format="html"),
                    nodes.raw("", render_text(name, inputs, outputs) + "\n", format="text")]

    app.add_directive("pydrake_system", PydrakeSystemDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
