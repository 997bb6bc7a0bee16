"""Generated blocks inside hand-written Markdown: the text between two marker comments.

A doc keeps ``<!-- BEGIN -->`` and ``<!-- END -->`` lines around every table a
``selfmotion tables`` action makes; :func:`replace_block` swaps what is between
them for a new body and leaves every other byte of the file as it was.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.output import write_text
from selfmotion.core.validation import read_text

__all__ = ["replace_block", "write_blocks"]


def replace_block(text: str, begin: str, end: str, body: str) -> str | None:
    """``text`` with the lines between the marker lines ``begin`` and ``end`` replaced
    by ``body`` (one trailing newline added), or None if the markers are not there."""
    pattern = re.compile(rf"({re.escape(begin)}\n).*?({re.escape(end)})", re.S)
    if not pattern.search(text):
        return None
    return pattern.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text, count=1)


def write_blocks(doc: Path, blocks: Mapping[str, tuple[str, str, str]]) -> list[str]:
    """Replace in ``doc`` every block of ``blocks`` (key -> (begin, end, body)) whose
    markers it has; returns the keys replaced. A doc with none of them is refused
    (SelfmotionError): it was most likely the wrong file."""
    text = read_text(doc, "Markdown file")
    done: list[str] = []
    for key, (begin, end, body) in blocks.items():
        new = replace_block(text, begin, end, body)
        if new is not None:
            text = new
            done.append(key)
    if not done:
        raise SelfmotionError(
            f"{doc} has none of the markers {', '.join(b for b, _, _ in blocks.values())}"
        )
    write_text(doc, text)
    return done
