"""Figures: sweep figures in the style of the paper's Figs. 8–10, snapshot pictures (Figs. 2–7,
the aggregate map of Fig. 3(h)) and run movies.  matplotlib with the Agg backend (no display)."""

from __future__ import annotations

import io
from pathlib import Path

from ..files import write_bytes_atomic

__all__ = ["save_figure"]


def save_figure(fig, path: str | Path, **options) -> Path:
    """``fig.savefig`` into memory, then written atomically (:mod:`protoimpact.files`): a full
    disk leaves no half-drawn figure and says which file it could not write.  The format is
    the file's suffix."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", **options)
    write_bytes_atomic(path, buf.getvalue())
    return path
