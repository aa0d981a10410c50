"""The Sec. 5 figures are written as PNG files from simulate() frames."""

from __future__ import annotations

import pytest

from closedloop import simulate
from closedloop.plots import paper_figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def short_runs():
    fa, nofa = (
        simulate("circle", "linf", duration=1.0),
        simulate("circle", fault_accommodation=False, duration=1.0),
    )
    sinus = simulate("sinusoid", "linf", duration=1.0)
    controllers = {
        c: simulate("comparison", "linf", controller=c, duration=1.0) for c in ("cascaded", "adaptive")
    }
    return {"with FA": fa, "without FA": nofa}, {"with FA": sinus}, controllers


def test_paper_figures_writes_figs_9_to_15_as_png(tmp_path, short_runs):
    written = paper_figures(*short_runs, tmp_path / "figures")
    assert [p.name[:5] for p in written] == [f"fig{n:02d}" for n in range(9, 16)]
    for path in written:
        assert path.read_bytes()[:8] == PNG_SIGNATURE
