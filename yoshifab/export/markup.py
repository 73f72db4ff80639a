"""Text inside XML and HTML: the characters that would be markup, escaped.

:func:`escape` is ``html.escape`` to the byte, kept here so that a build does
not import ``html`` (its entity table, 1.5 ms of every build's start-up) for
five replacements; ``tests/test_startup.py`` holds the two to the same text.
"""

from __future__ import annotations


def escape(text: str, quote: bool = True) -> str:
    """``&``, ``<`` and ``>`` as character references, and with ``quote`` ``"`` and ``'`` too (as ``html.escape``)."""
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")  # the ampersand first
    if quote:
        text = text.replace('"', "&quot;").replace("'", "&#x27;")
    return text
