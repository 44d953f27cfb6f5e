"""How every figure of the report draws a method: one colour (a hue, shaded per member) and
one marker per family of methods, a line style per member, and the page's figure width.
The run's figures, the sweep's and the closed loop's all read :func:`method_style`."""

from __future__ import annotations

import zlib
from dataclasses import dataclass

from ..methods.qp.backends import BACKENDS


@dataclass(frozen=True)
class Family:
    """A family of methods: its name in the legends, its members (method labels, in the
    order of their shades), the matplotlib colour map of its hue and its marker."""

    name: str
    members: tuple[str, ...]
    colours: str
    marker: str


#: The families, in the order the figures list them; a method of none is of :data:`OTHER`.
FAMILIES = (
    Family("SNS", ("sns", "sns-fast", "sns-optimal", "sns-fast[optimal]"), "Reds", "o"),
    Family("task priority", ("tp-scaled", "tp-clip"), "Greens", "^"),
    Family("qp-cascade", ("qp-cascade", *(f"qp-cascade[{b}]" for b in BACKENDS)), "Blues", "s"),
    Family("qp-lexls", ("qp-lexls",), "Purples", "D"),
    Family("daqp-hier", ("daqp-hier",), "Oranges", "v"),
    Family("qp-weighted", ("qp-weighted",), "YlOrBr", "P"),
)
#: The family of the methods of plug-ins.
OTHER = Family("other", (), "Greys", "X")
#: The line styles of a family's members, in the order of its members.
LINE_STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (1, 1)), (0, (8, 2)), (0, (3, 1, 1, 1, 1, 1)))
#: The width [in] of a figure that spans the page (1 in is 96 CSS px at its own size: 1250 px).
PAGE_WIDTH = 13.0


def family(method: str) -> Family:
    """The family of the method label ``method`` (``qp-cascade[daqp]`` is of ``qp-cascade``)."""
    name = method.split("[")[0]
    return next((f for f in FAMILIES if name in (m.split("[")[0] for m in f.members)), OTHER)


def _member(method: str, of: Family) -> tuple[int, int]:
    """The index of ``method`` among the members of ``of`` and their count (a label it does
    not list gets an index of its own from its name, the same in every figure)."""
    count = max(len(of.members), len(LINE_STYLES))
    if method in of.members:
        return of.members.index(method), max(len(of.members), 1)
    return zlib.crc32(method.encode()) % count, count


def method_style(method: str) -> dict:
    """The matplotlib keywords of ``method``'s line or points: ``color`` (its family's hue,
    darkest for the first member), ``marker`` (its family's), ``ls`` (its member's)."""
    import matplotlib

    of = family(method)
    index, count = _member(method, of)
    shade = 0.8 if count == 1 else 0.95 - 0.5 * index / (count - 1)
    colour = matplotlib.colors.to_hex(matplotlib.colormaps[of.colours](shade))
    return {"color": colour, "marker": of.marker, "ls": LINE_STYLES[index % len(LINE_STYLES)]}


def ordered(methods) -> list[str]:
    """``methods`` by family (in the order of :data:`FAMILIES`), then by member."""
    order = {f.name: k for k, f in enumerate((*FAMILIES, OTHER))}
    return sorted(dict.fromkeys(methods), key=lambda m: (order[family(m).name], _member(m, family(m))[0], m))


def family_legend(fig, methods, below: bool = True) -> None:
    """A legend of the families of ``methods`` (hue and marker) below ``fig``, or on its
    right."""
    from matplotlib.lines import Line2D

    families = list(dict.fromkeys(family(m) for m in ordered(methods)))
    handles = [Line2D([], [], color=method_style(f.members[0] if f.members else f.name)["color"], marker=f.marker,
                      ls="none", ms=8) for f in families]
    if below:
        fig.legend(handles, [f.name for f in families], loc="outside lower center", ncol=len(families),
                   frameon=False)
    else:
        fig.legend(handles, [f.name for f in families], loc="outside right upper", title="family")
