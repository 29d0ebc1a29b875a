"""Doxygen's input filter for qdmp's headers: their comments are plain ``//``
lines, written for a reader of the header; this turns each whole-line
comment into a ``///`` doc comment of what follows it, and the file's first
comment block into the file's description, so the reference is generated
from the comments as they are."""

import re
import sys

COMMENT = re.compile(r"^(\s*)//(?!/)(.*)$")


def doc_comments(lines):
    out = []
    in_first_block = True
    for line in lines:
        m = COMMENT.match(line)
        if m and in_first_block and not out:
            out.append("/// \\file")
        if m:
            out.append(f"{m.group(1)}///{m.group(2)}")
        else:
            out.append(line)
            in_first_block = False
    return out


if __name__ == "__main__":
    with open(sys.argv[1], encoding="utf-8") as f:
        print("\n".join(doc_comments(f.read().splitlines())))
