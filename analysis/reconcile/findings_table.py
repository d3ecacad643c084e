#!/usr/bin/env python3
"""[M]'s findings, finding by finding, in two programmes under the same rules: the literal
reading against the chosen default (issue: Table 1 again at the default), or any two campaigns.

Each folder is a campaign folder (manifest.json, fits.json, cases/) or a published one
(cases.csv and fits.json, as docs/table1). The verdicts are analysis/findings.py's, decided on
each programme's own cases; the table gives both verdicts with their evidence, whether the verdict
changed, and the count reproduced in each.

    python3 analysis/reconcile/findings_table.py docs/table1/literal docs/table1 [--markdown FILE] [--csv FILE]
"""
import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)
import findings as fd  # noqa: E402
import mhbs_run as mr  # noqa: E402
from score import Campaign  # noqa: E402


def verdicts(folder):
    """[(finding, verdict, evidence)] of a campaign folder or a published one."""
    if not os.path.isdir(folder):
        mr.fail(f"{folder}: no such folder (a campaign folder, or a published one with cases.csv and fits.json)")
    c = Campaign(folder)
    return fd.findings(c.cases, c.fits)


def table(old, new):
    """Rows (finding, old verdict, old evidence, new verdict, new evidence, changed), in the
    findings' order; a finding only one side could decide is still listed (the other '–')."""
    a = {t: (v, e) for t, v, e in old}
    b = {t: (v, e) for t, v, e in new}
    order = [t for t, _, _ in old] + [t for t, _, _ in new if t not in a]
    rows = []
    for t in order:
        va, ea = a.get(t, ("–", ""))
        vb, eb = b.get(t, ("–", ""))
        rows.append((t, va, ea, vb, eb, "yes" if va != vb else ""))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", help="the earlier programme (e.g. the literal reading)")
    ap.add_argument("new", help="the programme it is compared with (e.g. the chosen default)")
    ap.add_argument("--markdown", help="write the table here as Markdown")
    ap.add_argument("--csv", help="write the table here as CSV")
    a = ap.parse_args()
    rows = table(verdicts(a.old), verdicts(a.new))
    count = {side: sum(r[i] == fd.REPRODUCED for r in rows) for side, i in (("old", 1), ("new", 3))}
    lines = [f"Findings of [M] under the same rules (analysis/findings.py): {a.old} against {a.new}. "
             f"Reproduced: {count['old']} of {len(rows)} against {count['new']} of {len(rows)}; "
             f"{sum(r[5] == 'yes' for r in rows)} verdicts changed.", "",
             mr.md_table(["finding", "old", "old evidence", "new", "new evidence", "changed"], [list(r) for r in rows])]
    text = "\n".join(lines) + "\n"
    print(text)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["finding", "old_verdict", "old_evidence", "new_verdict", "new_evidence", "changed"])
            w.writerows(rows)


if __name__ == "__main__":
    main()
