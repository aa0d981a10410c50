"""Damage to a result file that leaves it well-formed: one digit of one number changed, in place.

Such a file still parses, has its rows, columns and case ids: only its checksum can tell.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path


def _other_digit(number: str) -> str:
    """``number`` with the last digit of its mantissa changed (5, or 6 where it was 5)."""
    mantissa, exponent = re.fullmatch(r"([^eE]*)(.*)", number).groups()  # type: ignore[union-attr]
    at = max(i for i, character in enumerate(mantissa) if character.isdigit())
    changed = "6" if mantissa[at] == "5" else "5"
    return mantissa[:at] + changed + mantissa[at + 1 :] + exponent


def change_a_digit_in_csv(path: Path, column: str) -> None:
    """Change one digit of ``column`` in the first data row of the CSV file ``path``."""
    header, first, *rest = path.read_text(encoding="utf-8").split("\n")
    fields = next(csv.reader([first]))
    assert ",".join(fields) == first, "a quoted field in the row: pick another file"
    at = header.split(",").index(column)
    fields[at] = _other_digit(fields[at])
    path.write_text("\n".join([header, ",".join(fields), *rest]), encoding="utf-8")


def change_a_digit_in_json(path: Path, key: str) -> None:
    """Change one digit of the number stored under ``key`` in the JSON file ``path``."""
    text = path.read_text(encoding="utf-8")
    match = re.search(rf'"{re.escape(key)}": (-?[0-9][0-9.eE+-]*)', text)
    assert match is not None, f"{key} holds no number in {path}"
    start, end = match.span(1)
    path.write_text(text[:start] + _other_digit(match.group(1)) + text[end:], encoding="utf-8")
