"""``apollo-descent radar-test`` and ``radar-sim``: the signal-level landing radar (Electronics, May 1967).

The parsers and printing live with the signal models in :mod:`apollo_descent.radar_signal.commands`
(a light module: the signal models are imported when a command runs); this module registers them.
"""

from __future__ import annotations

from ..radar_signal.commands import COMMANDS, add_parsers
from ..radar_signal.commands import run as _run

NAMES = tuple(COMMANDS)


def add_parser(commands, parser_class=None):
    return add_parsers(commands, parser_class)


def run(args, out, err) -> int:
    return _run(args, out, err)
