"""report.json: parameters, derived geometry, every finding, timings."""

from __future__ import annotations

import json


def report_bytes(report: dict) -> bytes:
    """Stable JSON: sorted keys, two-space indent, trailing newline."""
    return (json.dumps(report, indent=2, sort_keys=True, allow_nan=False) + "\n").encode()
