"""``apollo-descent new-scenario FILE``: write a commented scenario template to start from."""

from __future__ import annotations

from .common import PROG, api, check_outfile

NAMES = ("new-scenario",)


def add_parser(commands, parser_class=None):
    p = commands.add_parser(
        "new-scenario", help="write a commented scenario file (every field, its default and unit) to start from",
        description="Write a scenario TOML file that lists every section and field with its default value "
                    "(commented out, so the file flies the defaults until you change a line) and its kind "
                    "of value. Then edit it and fly it.",
        epilog=f"example: {PROG} new-scenario my_mission.toml && {PROG} fly my_mission.toml")
    p.add_argument("file", metavar="FILE", help="the scenario file to write (refused if it exists, unless --force)")
    p.add_argument("--force", action="store_true", help="replace an existing file")
    return p


def run(args, out, err) -> int:
    path = check_outfile(args.file, args.force, "new-scenario")
    path.write_text(api().scenario_template(), encoding="utf-8")
    print(f"scenario template written to {path}; fly it with: {PROG} fly {path}", file=out)
    return 0
