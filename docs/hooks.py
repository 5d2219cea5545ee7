"""mkdocs hook: ``<!-- cli-help -->`` in a page becomes the ``--help`` of every command, taken from
the installed command line at build time (so the page cannot drift from the program)."""

from __future__ import annotations

import contextlib
import io
import re


def _help(argv: list[str]) -> str:
    from apollo_descent.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        main(argv)
    return buf.getvalue().rstrip()


def on_page_markdown(markdown: str, page, config, files):  # noqa: ARG001 - mkdocs hook signature
    if "<!-- cli-help -->" not in markdown:
        return markdown
    top = _help(["--help"])
    commands = re.findall(r"^    ([a-z][a-z-]+)(?:\s|$)", top, flags=re.MULTILINE)
    parts = ["## apollo-descent", "", "```text", top, "```", ""]
    for c in dict.fromkeys(commands):
        parts += [f"## apollo-descent {c}", "", "```text", _help([c, "--help"]), "```", ""]
    return markdown.replace("<!-- cli-help -->", "\n".join(parts))
