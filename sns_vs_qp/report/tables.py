"""What every part of the report shares: a section, an HTML table, a figure as an image."""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass

import pandas as pd


@dataclass
class Section:
    """A section of the report: a title and its HTML body (already escaped where it shows data)."""

    title: str
    html: str


def html_table(frame: pd.DataFrame, **kw) -> str:
    """``frame`` as an HTML table without index (the report's table style); cells are escaped."""
    return frame.to_html(index=False, border=0, na_rep="-", **kw)


def svg_bytes(fig) -> bytes:
    """A matplotlib figure as SVG; the figure is closed. The SVG is the same for the same
    figure on any machine (no date, a fixed salt for its ids)."""
    import matplotlib
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "sns_vs_qp"}):
        # dpi: of the rasterized scatter points
        fig.savefig(buffer, format="svg", bbox_inches="tight", dpi=150, metadata={"Date": None})
    plt.close(fig)
    return buffer.getvalue()


def svg_uri(svg: bytes) -> str:
    """SVG as a data URI for an ``<img>``."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg).decode()


def svg_data_uri(fig) -> str:
    """A matplotlib figure as an SVG data URI for an ``<img>`` (:func:`svg_bytes`)."""
    return svg_uri(svg_bytes(fig))
