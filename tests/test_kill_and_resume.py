"""The application under faults: SIGKILL of ``bench`` and ``campaign`` mid-run, a corrupted file, a resume.

Each test runs the command uninterrupted for the reference, then again in a child process of its own
session that is killed with SIGKILL once its first result file is on disk. No process of that session
may be left (workers, forkserver, resource tracker), a result file is then corrupted (truncated,
header-only, or one digit of one number changed, which leaves it well-formed: only its checksum tells),
and the resumed run must name it, recompute it and give the uninterrupted run's rows (solve and wall
times aside, which are measured, not computed).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pandas as pd
import pytest

from auv_alloc.cli import main
from benchmarks.runner import TIMINGS, ResumeWarning
from tests.damage import change_a_digit_in_csv, change_a_digit_in_json

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def _session(pgid: int) -> list[str]:
    """The live (not zombie) processes of process group ``pgid``: 'pid name' each."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        name, fields = stat[stat.index("(") + 1 : stat.rindex(")")], stat[stat.rindex(")") + 2 :].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(f"{entry.name} {name}")
    return found


def _killed_midway(argv: list[str], folder: Path, pattern: str) -> None:
    """Run ``auv-alloc argv`` in its own session; SIGKILL it once ``folder`` holds a ``pattern`` file."""
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    child = subprocess.Popen(
        [sys.executable, "-m", "auv_alloc", *argv],
        cwd=ROOT,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120.0
    while not list(folder.glob(pattern)) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert child.poll() is None, "the run ended before it could be killed: give it more work"
    os.kill(child.pid, signal.SIGKILL)  # the parent only, as a crash or the OOM killer would
    child.wait()
    deadline = time.monotonic() + 10.0
    while _session(child.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _session(child.pid) == [], "processes outlived the killed run"


def _resumed(argv: list[str]) -> list[str]:
    """Run ``auv-alloc argv`` here; the ResumeWarning texts it gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ResumeWarning)
        assert main(argv) == 0
    return [str(w.message) for w in caught if issubclass(w.category, ResumeWarning)]


def test_bench_killed_then_resumed_over_a_corrupt_chunk_gives_the_uninterrupted_results(tmp_path, capsys):
    arguments = ["bench", "--allocators", "linf", "truncate", "hybrid", "--no-plots"]
    assert main([*arguments, "--jobs", "1", "--out", str(tmp_path / "reference")]) == 0
    out = tmp_path / "killed"
    _killed_midway([*arguments, "--jobs", "2", "--out", str(out)], out / "chunks", "*.csv")
    chunks = sorted((out / "chunks").glob("*.csv"))
    truncated = chunks[0]
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    messages = _resumed([*arguments, "--jobs", "2", "--resume", "--out", str(out)])
    assert any(str(truncated) in message for message in messages)
    chunks = sorted((out / "chunks").glob("*.csv"))
    header_only, changed = chunks[-1], chunks[1]
    header_only.write_text(header_only.read_text().splitlines()[0] + "\n")
    change_a_digit_in_csv(changed, "thrust_1")
    messages = _resumed([*arguments, "--jobs", "1", "--resume", "--out", str(out)])
    assert [message for message in messages if str(header_only) in message]
    assert [message for message in messages if f"{changed} does not match its checksum" in message]
    capsys.readouterr()
    reference = pd.read_csv(tmp_path / "reference" / "results.csv").drop(columns=list(TIMINGS))
    resumed = pd.read_csv(out / "results.csv").drop(columns=list(TIMINGS))
    pd.testing.assert_frame_equal(resumed, reference)


def test_campaign_killed_then_resumed_over_a_corrupt_run_file_gives_the_uninterrupted_results(
    tmp_path, capsys
):
    arguments = ["campaign", "--quick", "--no-plots"]
    assert main([*arguments, "--jobs", "1", "--out", str(tmp_path / "reference")]) == 0
    out = tmp_path / "killed"
    _killed_midway([*arguments, "--jobs", "2", "--out", str(out)], out / "runs", "*.json")
    record = sorted((out / "runs").glob("*.json"))[0]
    record.write_text(record.read_text()[:200])  # a cut JSON document
    messages = _resumed([*arguments, "--jobs", "2", "--out", str(out)])
    # "does not match its checksum", or "has no readable checksum" if the kill fell between the two writes
    assert any(f"{record} " in message and "checksum" in message for message in messages)
    changed = sorted((out / "runs").glob("*.json"))[-1]  # then one digit of a finished record
    change_a_digit_in_json(changed, "rms_position_error")
    messages = _resumed([*arguments, "--jobs", "2", "--out", str(out)])
    assert any(f"{changed} does not match its checksum" in message for message in messages)
    capsys.readouterr()
    reference = pd.read_csv(tmp_path / "reference" / "results.csv").drop(columns="wall_time")
    resumed = pd.read_csv(out / "results.csv").drop(columns="wall_time")
    pd.testing.assert_frame_equal(resumed, reference)
