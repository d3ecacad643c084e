#!/usr/bin/env python3
"""No committed result names the machine it ran on: no absolute path of a user's or a scratch
folder in docs/ (Markdown, CSV, JSON, HTML, TOML) or in README.md.
usage: no_machine_paths.py <source dir>"""
import os
import re
import sys

src = sys.argv[1]
# an absolute path of a home, scratch or work folder, standing alone (not the tail of a URL)
PATTERN = re.compile(r'(?:^|[\s"\'`(=,\[>])(/(?:work|home|root|tmp|Users|mnt|scratch|srv|data|var/tmp)/[^\s"\'`)<>]*)'
                     r'|(?:^|[\s"\'`(=,\[])([A-Za-z]:\\\\[^\s"\'`<>]+)')
bad = []
files = [os.path.join(src, "README.md")]
for root, _, names in os.walk(os.path.join(src, "docs")):
    files += [os.path.join(root, n) for n in names if n.endswith((".md", ".csv", ".json", ".html", ".toml", ".txt"))]
for f in files:
    with open(f, encoding="utf-8", errors="replace") as fh:
        for k, line in enumerate(fh, 1):
            for m in PATTERN.finditer(line):
                bad.append(f"{os.path.relpath(f, src)}:{k}: {(m.group(1) or m.group(2))[:80]}")
# the checker itself must catch what it is for
assert PATTERN.search('"campaign": "/work/runs/table1"') and PATTERN.search("see /home/me/x.csv")
assert not PATTERN.search("https://example.org/home/page") and not PATTERN.search("runs/table1/cases")
if bad:
    print("absolute machine paths in committed results:\n  " + "\n  ".join(bad))
    sys.exit(1)
print(f"no machine paths in {len(files)} files")
