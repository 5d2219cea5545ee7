"""``apollo-descent compare-record [SCENARIO] [--out DIR] [--force]``: placeholder, filled in below."""

from __future__ import annotations

import argparse


def add_parser(subparsers, parser_class=argparse.ArgumentParser):
    p = subparsers.add_parser("compare-record", help="fly a scenario and compare it with the Apollo 11 record")
    p.add_argument("scenario", nargs="?", default="apollo11-flown")
    return p


def main(args, out=None) -> int:
    return 0
