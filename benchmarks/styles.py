"""One drawing style per allocator, shared by every benchmark figure and the notebooks.

Allocators come in four families, :data:`FAMILIES`: the pseudo-inverses and their saturations
(Eqs. 13-17), QPSO (Eqs. 18-23), the exact solvers, and the firmware mixers. A family has one colour
(:data:`FAMILY_COLOURS`, for a figure that groups by family, such as the runtime boxes) and one panel in
the figures that draw a family per panel. Inside a family every allocator has its own colour, clearly
apart from its siblings' (they share a panel), and its own marker; exact methods (they reach the
optimum of their problem whenever it exists) are drawn with filled markers, approximate and heuristic
ones hollow. A name not in :data:`STYLES` (an allocator registered later, or a variant label) gets a
grey style of its own marker, in the family ``other``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Style:
    """How one allocator is drawn: matplotlib colour and marker; ``exact`` draws the marker filled;
    ``family`` is one of :data:`FAMILIES` (or ``other``)."""

    colour: str
    marker: str
    exact: bool
    family: str = "other"

    def scatter(self) -> dict[str, Any]:
        """Keyword arguments of ``Axes.scatter`` for this style."""
        if self.exact:
            return {"color": self.colour, "marker": self.marker}
        return {"facecolors": "none", "edgecolors": self.colour, "marker": self.marker}

    def line(self) -> dict[str, Any]:
        """Keyword arguments of ``Axes.plot`` (markers only) for this style."""
        face = self.colour if self.exact else "none"
        return {"color": self.colour, "marker": self.marker, "markerfacecolor": face, "linestyle": "none"}


#: The allocator families, in the order figures draw them.
FAMILIES: tuple[str, ...] = ("pseudo-inverse", "QPSO", "exact", "firmware mixer")
#: One colour per family (and grey for ``other``): blue, red, black, orange.
FAMILY_COLOURS: dict[str, str] = {
    "pseudo-inverse": "#1f77b4",
    "QPSO": "#d62728",
    "exact": "#222222",
    "firmware mixer": "#ff7f0e",
    "other": "#8c8c8c",
}

_PSEUDO, _QPSO, _EXACT, _FIRMWARE = FAMILIES
#: name -> style. Within a family the colours are far apart (matplotlib's tab10), so a family's panel
#: tells its members apart by colour alone; across families the marker and fill differ too.
STYLES: dict[str, Style] = {
    "pinv": Style("#1f77b4", "o", False, _PSEUDO),
    "wpinv": Style("#ff7f0e", "s", False, _PSEUDO),
    "wpinv-eq17": Style("#2ca02c", "D", False, _PSEUDO),
    "truncate": Style("#d62728", "^", False, _PSEUDO),
    "scale": Style("#9467bd", "v", False, _PSEUDO),
    "inverse": Style("#8c564b", "<", False, _PSEUDO),
    "qpso-1d": Style("#d62728", ">", False, _QPSO),
    "qpso": Style("#1f77b4", "p", False, _QPSO),
    "hybrid": Style("#2ca02c", "h", False, _QPSO),
    "linf": Style("#000000", "o", True, _EXACT),
    "linf-cvxpy": Style("#ff7f0e", "s", True, _EXACT),
    "casadi": Style("#8c564b", "D", True, _EXACT),
    "direct": Style("#9467bd", "^", True, _EXACT),
    "qp": Style("#bcbd22", "v", True, _EXACT),
    "qp-osqp": Style("#17becf", "P", True, _EXACT),
    "ardusub": Style("#e377c2", "X", False, _FIRMWARE),
    "px4": Style("#1f77b4", "*", False, _FIRMWARE),
    "px4-desaturate": Style("#2ca02c", "d", False, _FIRMWARE),
}
#: Markers for names outside :data:`STYLES`, in turn.
SPARE_MARKERS = "X*d8H"


def style(name: str, spare: int = 0) -> Style:
    """The style of ``name``; an unknown one gets grey and the ``spare``-th spare marker."""
    return STYLES.get(name, Style("0.5", SPARE_MARKERS[spare % len(SPARE_MARKERS)], False))


def family_of(name: str) -> str:
    """The family of allocator ``name``: one of :data:`FAMILIES`, or ``other``."""
    return style(name).family


def by_family(names: list[str]) -> dict[str, list[str]]:
    """``names`` grouped by family, the families in the order of :data:`FAMILIES` (``other`` last), each
    family's names in their given order; families without a name are left out."""
    order = [*FAMILIES, "other"]
    groups: dict[str, list[str]] = {family: [] for family in order}
    for name in names:
        groups[family_of(name)].append(name)
    return {family: members for family, members in groups.items() if members}


#: The legend title that explains filled and hollow markers.
LEGEND_TITLE = "filled: exact, hollow: approximate"
