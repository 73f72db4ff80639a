"""The small error hierarchy of yoshifab.

``ParamError`` is bad input (the CLI exits 2 and writes nothing);
``GeometryError`` is a modelling stage that could not produce a valid value;
``CheckFailed`` is a validation that failed on a built design (exit 1).
"""

from __future__ import annotations


class YoshifabError(Exception):
    """Base class of every error yoshifab raises on purpose."""


class ParamError(YoshifabError, ValueError):
    """A parameter is unknown, malformed or outside its bound.

    Args:
        name: the parameter at fault, as the user spells it.
        message: what is wrong, naming the bound.
        fix: what the user can do about it.
    """

    def __init__(self, name: str, message: str, fix: str):
        self.name = name
        self.message = message
        self.fix = fix
        super().__init__(f"{name}: {message}; fix: {fix}")


class GeometryError(YoshifabError):
    """A geometric stage produced an empty or invalid value."""


class CheckFailed(YoshifabError):
    """Validation of a built design failed; carries the failing findings."""

    def __init__(self, findings):
        self.findings = tuple(findings)
        lines = "; ".join(f"{f.check} at {f.where}: {f.message}" for f in self.findings)
        super().__init__(f"validation failed: {lines}")
