#!/usr/bin/env python3
"""Checks that every relative link of palm's documentation points at a file or folder that exists.

    python3 tests/style/check_links.py [ROOT]

Reads README.md, CONTRIBUTING.md, FAULTS.md, BENCHMARKS.md and every docs/**/*.md under ROOT (the
repository, default: two folders above this script). A link is a Markdown link or image,
[text](target) or ![alt](target); targets with a scheme (https:, mailto:) and pure anchors (#...)
are not checked; a target's own anchor (file.md#part) is dropped before the check. Code spans and
fenced code blocks are skipped. Exit status 0 when every link resolves, 1 otherwise (each broken
link printed as FILE:LINE: target), 2 on a bad argument.
"""
import re
import sys
from pathlib import Path

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def documents(root):
    for name in ("README.md", "CONTRIBUTING.md", "FAULTS.md", "BENCHMARKS.md"):
        if (root / name).is_file():
            yield root / name
    docs = root / "docs"
    if docs.is_dir():
        yield from sorted(docs.rglob("*.md"))


def broken_links(path):
    fenced = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        text = re.sub(r"`[^`]*`", "", line)
        for target in LINK.findall(text):
            if SCHEME.match(target) or target.startswith("#"):
                continue
            file_part = target.split("#", 1)[0]
            if not (path.parent / file_part).exists():
                yield number, target


def main(argv):
    if len(argv) > 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = Path(argv[1]) if len(argv) == 2 else Path(__file__).resolve().parents[2]
    if not root.is_dir():
        print(f"check_links: {root}: not a folder", file=sys.stderr)
        return 2
    checked = failed = 0
    for doc in documents(root):
        for number, target in broken_links(doc):
            print(f"{doc.relative_to(root)}:{number}: {target}")
            failed += 1
        checked += 1
    print(f"check_links: {checked} documents, {failed} broken links")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
