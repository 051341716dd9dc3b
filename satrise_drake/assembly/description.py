"""What a robot description says that Drake's parsed plant does not keep, and its text
for Drake's string parser.

Drake's URDF parser keeps a joint's ``<limit effort>`` only on the actuator of the joint's
``<transmission>`` (a joint without one gets no actuator), and it warns about, then drops, a
joint's ``<dynamics friction>``, a transmission's ``<mechanicalReduction>`` and (in a
continuous plant) nothing of a ``<mimic>`` but its coupler constraint. ``read_description``
reads those few elements back, so the loader can give a joint without a transmission its
effort limit and say per joint what Drake left out (``assembly.arm``). It reads the file as
Drake does, with no namespace processing, so ``drake:`` attributes without an ``xmlns``
declaration (which Drake accepts) are plain attribute names here too.

``description_text`` gives Drake's string parser the file's text without some of its
elements (collision elements a scene graph must not see: Drake processes a collision mesh
the moment it is registered, and cannot take STL or DAE ones; a mimic Drake refuses in a
continuous plant), cut by their byte spans, its relative file references made absolute,
everything else as written.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from xml.parsers import expat


@dataclass(frozen=True)
class DescriptionFacts:
    """Per joint name, what the description gives that the plant does not keep."""

    # <limit effort> (URDF) or <axis><limit><effort> (SDFormat) [N m or N], where positive.
    efforts: dict[str, float] = field(default_factory=dict)
    # A transmission's <mechanicalReduction> other than 1.
    reductions: dict[str, float] = field(default_factory=dict)
    # <dynamics friction> other than 0 [N m].
    friction: dict[str, float] = field(default_factory=dict)
    # <mimic>: the joint it follows, its multiplier and offset.
    mimics: dict[str, tuple[str, float, float]] = field(default_factory=dict)
    # The joint's type attribute (URDF).
    types: dict[str, str] = field(default_factory=dict)
    # The line of each <inertial> element -> its link (to name the body of Drake's warning
    # about an inertia, which gives the line).
    inertial_lines: dict[int, str] = field(default_factory=dict)


def _number(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


class _Reader:
    """An expat handler collecting ``DescriptionFacts`` from URDF or SDFormat text."""

    def __init__(self, parser):
        self.parser = parser
        self.stack: list[str] = []
        self.link = ""  # the link being read
        self.joint = ""  # the joint being read
        self.transmission_joints: list[str] = []
        self.reduction = math.nan
        self.text: list[str] = []
        self.facts = DescriptionFacts()

    def start(self, tag: str, attributes: dict) -> None:
        parent = self.stack[-1] if self.stack else ""
        self.stack.append(tag)
        self.text = []
        if tag == "link" and parent in ("robot", "model"):
            self.link = attributes.get("name", "")
        elif tag == "inertial" and parent == "link" and self.link:
            self.facts.inertial_lines[self.parser.CurrentLineNumber] = self.link
        if tag == "joint" and parent in ("robot", "model"):
            self.joint = attributes.get("name", "")
            if self.joint and "type" in attributes:
                self.facts.types[self.joint] = attributes["type"]
        elif tag == "joint" and parent == "transmission":
            self.transmission_joints.append(attributes.get("name", ""))
        elif tag == "transmission":
            self.transmission_joints, self.reduction = [], math.nan
        elif self.joint and parent == "joint":
            if tag == "limit":
                self._effort(attributes.get("effort"))
            elif tag == "dynamics":
                friction = _number(attributes.get("friction"))
                if math.isfinite(friction) and friction != 0.0:
                    self.facts.friction[self.joint] = friction
            elif tag == "mimic":
                self.facts.mimics[self.joint] = (
                    attributes.get("joint", ""),
                    _number(attributes.get("multiplier", 1.0)),
                    _number(attributes.get("offset", 0.0)))

    def _effort(self, text) -> None:
        effort = _number(text)
        if math.isfinite(effort) and effort > 0:
            self.facts.efforts[self.joint] = effort

    def end(self, tag: str) -> None:
        text = "".join(self.text).strip()
        self.stack.pop()
        if tag == "mechanicalReduction":
            self.reduction = _number(text)
        elif tag == "effort" and self.stack[-2:] == ["axis", "limit"] and self.joint:
            self._effort(text)  # SDFormat: <joint><axis><limit><effort>
        elif tag == "transmission":
            if math.isfinite(self.reduction) and self.reduction != 1.0:
                for joint in self.transmission_joints:
                    if joint:
                        self.facts.reductions[joint] = self.reduction
        elif tag == "joint" and self.stack and self.stack[-1] in ("robot", "model"):
            self.joint = ""

    def characters(self, data: str) -> None:
        self.text.append(data)


def read_description(path: str) -> DescriptionFacts:
    """The ``DescriptionFacts`` of a URDF or SDFormat file (empty for other formats, or
    where the file does not parse: Drake's own parse names that problem)."""
    if not path.lower().endswith((".urdf", ".sdf")):
        return DescriptionFacts()
    parser = expat.ParserCreate()
    reader = _Reader(parser)
    parser.StartElementHandler = reader.start
    parser.EndElementHandler = reader.end
    parser.CharacterDataHandler = reader.characters
    try:
        with open(path, "rb") as stream:
            parser.ParseFile(stream)
    except (expat.ExpatError, OSError):
        return DescriptionFacts()
    return reader.facts


def _spans(data: bytes, tags: tuple[str, ...]) -> list[tuple[int, int]] | None:
    """The byte spans of the elements named ``tags`` in ``data`` (outermost only), or None
    where expat cannot read it (Drake then names the problem). Read without namespace
    processing, as Drake reads it."""
    spans, open_at, depth = [], [], [0]
    parser = expat.ParserCreate()

    def start(tag, attributes):
        if tag in tags:
            if depth[0] == 0:
                begin = parser.CurrentByteIndex
                close = data.index(b">", begin)  # the start tag's end
                # An empty element (<tag .../>) ends with its start tag.
                open_at.append((begin, close + 1 if data[close - 1:close] == b"/" else None))
            depth[0] += 1

    def end(tag):
        if tag in tags:
            depth[0] -= 1
            if depth[0] == 0:
                begin, stop = open_at.pop()
                if stop is None:  # at "</tag>"
                    stop = data.index(b">", parser.CurrentByteIndex) + 1
                spans.append((begin, stop))

    parser.StartElementHandler, parser.EndElementHandler = start, end
    try:
        parser.Parse(data, True)
    except expat.ExpatError:
        return None
    return spans


_URDF_REFERENCE = re.compile(rb"""(\bfilename\s*=\s*)(["'])(.*?)\2""", re.DOTALL)
_SDF_REFERENCE = re.compile(rb"(<uri>\s*)(.*?)(\s*</uri>)", re.DOTALL)


def description_text(path: str, kind: str, drop: tuple[str, ...]) -> str | None:
    """The text of the description at ``path`` without its ``drop`` elements, its relative
    file references made absolute (a string has no folder of its own), everything else as
    written; None where nothing is dropped (the file itself is parsed) or expat cannot
    read it."""
    with open(path, "rb") as stream:
        data = stream.read()
    spans = _spans(data, drop)
    if not spans:
        return None
    kept, position = [], 0
    for begin, stop in spans:
        kept.append(data[position:begin])
        position = stop
    kept.append(data[position:])
    text = b"".join(kept)
    folder = os.path.dirname(path).encode()

    def absolute(reference: bytes) -> bytes:
        # Drake's string parser takes a file only as an absolute file:// URI.
        if b"://" in reference:
            return reference
        return b"file://" + os.path.normpath(os.path.join(folder, reference))

    if kind == "urdf":
        text = _URDF_REFERENCE.sub(lambda m: m.group(1) + m.group(2) + absolute(m.group(3))
                                   + m.group(2), text)
    elif kind == "sdf":
        text = _SDF_REFERENCE.sub(lambda m: m.group(1) + absolute(m.group(2).strip())
                                  + m.group(3), text)
    return text.decode("utf-8", errors="replace")
