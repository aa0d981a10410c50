"""``auv-alloc``: the command line (a first version: list the allocators)."""

from __future__ import annotations

import argparse
import sys

import allocators


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="auv-alloc", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the registered allocators")
    args = parser.parse_args(argv)
    if args.command == "list":
        for name, text in allocators.describe().items():
            print(f"{name:12s} {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
