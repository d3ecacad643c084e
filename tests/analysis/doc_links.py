#!/usr/bin/env python3
"""Every relative link in README.md and docs/**/*.md names a file or folder of the repository
(outside code blocks; web links and in-page anchors are not checked): a reader following the
documentation never lands on nothing.
usage: doc_links.py <source dir>"""
import glob
import os
import re
import sys

src = sys.argv[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
files = [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "**", "*.md"), recursive=True))
bad = []
for f in files:
    with open(f, encoding="utf-8") as h:
        text = re.sub(r"```.*?```", "", h.read(), flags=re.S)
    for m in LINK.finditer(text):
        target = m.group(1)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue
        path = target.split("#")[0]
        if path and not os.path.exists(os.path.normpath(os.path.join(os.path.dirname(f), path))):
            bad.append(f"{os.path.relpath(f, src)}: ({target})")
assert LINK.search("see [the design](design.md#scoring).").group(1) == "design.md#scoring"
if bad:
    print("links to nothing:\n  " + "\n  ".join(bad))
    sys.exit(1)
print(f"doc links: every relative link of {len(files)} Markdown files resolves")
