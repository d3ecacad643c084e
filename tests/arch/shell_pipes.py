#!/usr/bin/env python3
"""No `producer | grep -q` in a shell script that sets pipefail (tests/, analysis/, scripts/,
.ci/): grep -q exits at its first match, the producer still writing gets SIGPIPE, and pipefail
turns a match into a failure at random (a CI run failed so). Match a here-string or a file instead.
usage: shell_pipes.py <source dir>"""
import os
import re
import sys

src = sys.argv[1]
PIPE_Q = re.compile(r"\|\s*grep\s+-[A-Za-z]*q")
bad = []
for top in ("tests", "analysis", "scripts", ".ci"):
    for root, _, files in os.walk(os.path.join(src, top)):
        for name in sorted(files):
            path = os.path.join(root, name)
            try:
                with open(path, encoding="utf-8") as f:
                    text = f.read()
            except (UnicodeDecodeError, OSError):
                continue
            if not (name.endswith(".sh") or text.startswith("#!/usr/bin/env bash") or text.startswith("#!/bin/bash")):
                continue
            if "pipefail" not in text:
                continue
            for k, line in enumerate(text.splitlines(), 1):
                if PIPE_Q.search(line) and not line.lstrip().startswith("#"):
                    bad.append(f"{os.path.relpath(path, src)}:{k}: {line.strip()[:100]}")
assert PIPE_Q.search('echo "$out" | grep -q x') and not PIPE_Q.search('grep -q x <<< "$out"')
if bad:
    print("pipes into grep -q under pipefail (SIGPIPE makes them fail at random):\n  " + "\n  ".join(bad))
    sys.exit(1)
print("shell pipes: no producer piped into grep -q under pipefail")
