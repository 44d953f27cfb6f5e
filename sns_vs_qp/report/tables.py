"""What every part of the report shares: a section, an HTML table (in a box of the page's
width that scrolls what does not fit), a matrix of counts, a figure as an image."""

from __future__ import annotations

import base64
import html
import io
import re
from dataclasses import dataclass

import pandas as pd


@dataclass
class Section:
    """A section of the report: a title and its HTML body (already escaped where it shows data)."""

    title: str
    html: str


#: A header cell as pandas writes it (its text escaped: no ``<`` in it).
_HEADER = re.compile(r"(<th[^>]*>)([^<]*)(</th>)")


def scroll_box(table: str) -> str:
    """``table`` (HTML) in a box as wide as the page at most, that scrolls a wider table."""
    return f'<div class="table-scroll">{table}</div>'


def html_table(frame: pd.DataFrame, **kw) -> str:
    """``frame`` as an HTML table without index (the report's table style) in a
    :func:`scroll_box`; cells are escaped, a header may wrap after each ``_``."""
    table = frame.to_html(index=False, border=0, na_rep="-", **kw)
    return scroll_box(_HEADER.sub(lambda m: m[1] + m[2].replace("_", "_<wbr>") + m[3], table))


_FLAG = ' class="flag"'


def matrix_html(cells: pd.DataFrame, row: str, column: str, corner: str = "", columns: list | None = None) -> str:
    """A matrix as an HTML table in a :func:`scroll_box`: a row per value of ``cells[row]``
    and a column per value of ``cells[column]`` (in their order in ``cells``, or that of
    ``columns``), each cell its ``text`` (escaped; '-' where ``cells`` has none),
    highlighted (class ``flag``) where its ``flag`` is true; ``corner`` heads the first column."""
    rows = list(dict.fromkeys(cells[row]))
    columns = list(dict.fromkeys(cells[column])) if columns is None else columns
    text = cells.pivot(index=row, columns=column, values="text").reindex(index=rows, columns=columns)
    flag = cells.pivot(index=row, columns=column, values="flag").reindex(index=rows, columns=columns).eq(True)
    header = "".join(f"<th>{html.escape(str(c))}</th>" for c in [corner, *columns])
    body = []
    for label, values in text.iterrows():
        tds = "".join(f"<td{_FLAG if flag.at[label, c] else ''}>{html.escape(str(v)) if pd.notna(v) else '-'}</td>"
                      for c, v in values.items())
        body.append(f"<tr><td>{html.escape(str(label))}</td>{tds}</tr>")
    return scroll_box(f'<table class="matrix"><thead><tr>{header}</tr></thead><tbody>{"".join(body)}</tbody></table>')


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
