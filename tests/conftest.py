"""Hypothesis profiles: ``ci`` (default, what CI runs) and ``long`` (HYPOTHESIS_PROFILE=long, on demand);
the one quick reproduction of the paper that test_cli and test_experiments share."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile(
    "long", max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist's own hook, which reads the groups
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked ``slow`` run only when asked for (``-m slow``): CI and a plain ``pytest`` skip them.

    The tests that read :func:`quick_reproduction` share one worker (``--dist loadgroup``): the
    reproduction is then run once per session, not once per worker.
    """
    for item in items:
        if "quick_reproduction" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("quick_reproduction"))
    if "slow" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="slow: run with -m slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def quick_reproduction(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str]:
    """``auv-alloc reproduce --quick`` once per session: (output directory, exit code, stdout)."""
    from auv_alloc import cli

    out = tmp_path_factory.mktemp("reproduce")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = cli.main(["reproduce", "--quick", "--out", str(out)])
    return out, code, printed.getvalue()
