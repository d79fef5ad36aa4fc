"""What palm's benchmark scripts share besides their processes (deploy/palm_proc.py starts and
ends those): writing a section of a markdown report (BENCHMARKS.md, out/bench/*.md) between its
markers."""

import os


def write_section(markdown, begin, end, section):
    """Replaces the text from `begin` to `end` (the markers included, `section` carries them) in
    `markdown`, or appends `section` when the markers are not there yet."""
    text = open(markdown).read() if os.path.exists(markdown) else "# palm benchmarks\n"
    os.makedirs(os.path.dirname(os.path.abspath(markdown)), exist_ok=True)
    if begin in text and end in text:
        text = text[:text.index(begin)] + section + text[text.index(end) + len(end) + 1:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(markdown, "w") as f:
        f.write(text)
