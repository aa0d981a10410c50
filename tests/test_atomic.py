"""Result files (benchmarks.atomic): written whole or not at all, and a checksummed file read back only if
it is byte for byte what was written."""

from __future__ import annotations

import hashlib

import pytest

from benchmarks import atomic

TEXT = "case_id,residual\nodin/healthy/1,0.0123456789\n"


def test_a_checksummed_file_reads_back_as_written_and_its_checksum_is_sha256sums(tmp_path):
    path = atomic.write_text(tmp_path / "chunk.csv", TEXT, checksum=True)
    assert atomic.read_verified(path) == TEXT
    # the checksum file is in sha256sum's format, computed here from the bytes on disk
    expected = f"{hashlib.sha256(path.read_bytes()).hexdigest()}  chunk.csv\n"
    assert atomic.checksum_path(path).read_text() == expected
    assert atomic.checksum_path(path).name == "chunk.csv.sha256"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chunk.csv", "chunk.csv.sha256"]  # no temp left


def test_a_single_changed_digit_is_caught_and_the_file_named(tmp_path):
    path = atomic.write_text(tmp_path / "chunk.csv", TEXT, checksum=True)
    path.write_text(TEXT.replace("0.0123456789", "0.0123456788"))  # still a valid CSV of the same shape
    with pytest.raises(atomic.ChecksumError, match=r"chunk\.csv does not match its checksum"):
        atomic.read_verified(path)


def test_a_file_without_its_checksum_is_refused(tmp_path):
    path = atomic.write_text(tmp_path / "chunk.csv", TEXT)  # written without a checksum
    with pytest.raises(
        atomic.ChecksumError, match=r"chunk\.csv has no readable checksum in chunk\.csv\.sha256"
    ):
        atomic.read_verified(path)


def test_a_file_rewritten_after_its_checksum_is_refused(tmp_path):
    # a kill between the file and its checksum leaves the old checksum beside the new file
    path = atomic.write_text(tmp_path / "chunk.csv", TEXT, checksum=True)
    atomic.write_text(path, TEXT + "odin/healthy/2,0.5\n")
    with pytest.raises(atomic.ChecksumError, match="does not match its checksum"):
        atomic.read_verified(path)
