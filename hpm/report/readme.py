"""Copy generated tables into the README (and docs/results.md, docs/learning.md) between markers, so that
their copies cannot drift from what the report rule wrote.

    <!-- generated: docs/figure4/returns.md -->

    (replaced by that file's content, verbatim, between two blank lines)

    <!-- end generated -->

The path in a marker is relative to the repository root. After the report rule has refreshed
docs/quick/:

    python -m hpm.report.readme            # rewrite the blocks of README.md and docs/results.md
    python -m hpm.report.readme --check    # write nothing; exit 1 naming each block that differs
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from hpm.io import atomic_path

ROOT = Path(__file__).resolve().parent.parent.parent
PAGES = ("README.md", "docs/results.md", "docs/learning.md")  # the files that hold generated blocks
START = re.compile(r"<!-- generated: (\S+) -->")
BLOCK = re.compile(r"(<!-- generated: (?P<source>\S+) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


class SpliceError(ValueError):
    pass


def block_body(source: Path) -> str:
    """What a block holds: the source file verbatim, with a blank line on either side."""
    return "\n" + source.read_text().rstrip("\n") + "\n\n"


def splice(text: str, root: Path) -> tuple[str, list[str]]:
    """The text with every block replaced by its source under `root`, and the sources of the
    blocks that changed."""
    if len(START.findall(text)) != len(BLOCK.findall(text)):
        raise SpliceError("a '<!-- generated: ... -->' marker has no '<!-- end generated -->' after it")
    changed: list[str] = []

    def replace(match: re.Match) -> str:
        name = match["source"]
        source = root / name
        if not source.is_file():
            raise SpliceError(f"block '<!-- generated: {name} -->' names {source}, which does not exist")
        body = block_body(source)
        if body != match["body"]:
            changed.append(name)
        return match.group(1) + body + match.group(4)

    return BLOCK.sub(replace, text), changed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hpm.report.readme", description=__doc__.split("\n")[0])
    parser.add_argument("pages", nargs="*", default=PAGES, help="files with blocks, relative to --root")
    parser.add_argument("--root", type=Path, default=ROOT, help="the repository root (default: this checkout)")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a block differs")
    args = parser.parse_args(argv)
    stale = False
    for name in args.pages:
        page = args.root / name
        try:
            new, changed = splice(page.read_text(), args.root)
        except (SpliceError, FileNotFoundError) as error:
            print(f"{name}: {error}", file=sys.stderr)
            return 2
        if args.check:
            for source in changed:
                print(f"{name}: block '<!-- generated: {source} -->' differs from {source}; "
                      "run python -m hpm.report.readme", file=sys.stderr)
            stale = stale or bool(changed)
        elif changed:
            with atomic_path(page) as tmp:
                tmp.write_text(new)
            print(f"{name}: updated {', '.join(changed)}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
