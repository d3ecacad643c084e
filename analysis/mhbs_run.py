"""What every analysis script of mhbs needs: open a run folder, read its CSV files with a clear
error when a column is missing, get matplotlib (or say how to install it) and save a figure.
Only reading and plotting: the numbers (theory included) come from the run's own output.

    import mhbs_run as mr
    run = mr.Run("runs/cu_ref", scene="biaxial")
    ts = run.csv("timeseries.csv", ["axial_strain", "q_Pa"])
    plt = mr.pyplot()
"""
import csv
import gzip
import json
import math
import os
import sys


def fail(message):
    """Stop the script with `error: message` and exit code 1."""
    sys.exit(f"error: {message}")


def pyplot():
    """matplotlib.pyplot with the Agg backend, or stop saying how to get it."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fail("matplotlib is missing; install Debian's python3-matplotlib and run with /usr/bin/python3 "
             "(scripts/python-with-matplotlib prints the interpreter that has it)")
    return plt


def portable(path):
    """A path as committed results may name it: relative to the working folder when it lies below
    it, else the folder's name alone (never an absolute path of the machine it ran on)."""
    if not path:
        return path
    rel = os.path.relpath(os.path.abspath(path))
    return rel if not rel.startswith("..") else os.path.basename(os.path.normpath(path))


def md_table(headers, rows):
    """A Markdown table (cells as text, '|' escaped), ending in a newline."""
    def cell(x):
        return str(x).replace("|", "\\|")
    return "\n".join(["| " + " | ".join(cell(h) for h in headers) + " |", "|" + "---|" * len(headers)] +
                      ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]) + "\n"


def number(text):
    """A CSV cell as a float (empty cells are NaN)."""
    return float(text) if text not in ("", None) else math.nan


def read_csv(path, need=(), what="a time series"):
    """Columns of a CSV file (or a gzipped one, *.gz) as {name: [float, ...]}; every name in `need`
    must be there."""
    if not os.path.exists(path):
        fail(f"{path} not found")
    with (gzip.open(path, "rt", newline="") if path.endswith(".gz") else open(path, newline="")) as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        columns = reader.fieldnames or []
    missing = [k for k in need if k not in columns]
    if missing:
        fail(f"{path} lacks the column(s) {', '.join(missing)}: not {what}")
    out = {k: [] for k in columns}
    for r in rows:
        for k in columns:
            try:
                out[k].append(number(r[k]))
            except ValueError:
                out[k].append(r[k])
    return out


class Run:
    """A run folder written by `mhbs run`: its summary and its files."""

    def __init__(self, folder, scene=None):
        self.folder = folder
        self.name = os.path.basename(os.path.normpath(folder))
        path = os.path.join(folder, "summary.json")
        if not os.path.exists(path):
            fail(f"{path} not found (is {folder} a run folder written by `mhbs run`?)")
        with open(path) as f:
            self.summary = json.load(f)
        if scene and self.summary.get("scene") != scene:
            fail(f"{folder} is a {self.summary.get('scene')} run, not a {scene} run")

    def path(self, name):
        return os.path.join(self.folder, name)

    def csv(self, name, need=(), what=None):
        return read_csv(self.path(name), need, what or f"a {self.summary.get('scene')} {name}")

    def get(self, key, default=math.nan):
        """A top-level summary number (NaN when missing or null)."""
        v = self.summary.get(key, default)
        return default if v is None else v


def save(fig, path):
    """Write the figure as PNG and print its path (what the tests and dev.sh look for)."""
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(path)
