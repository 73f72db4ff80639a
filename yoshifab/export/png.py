"""A matplotlib figure as PNG bytes, with no software stamp (same input, same bytes)."""

from __future__ import annotations

import io


def figure_png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
