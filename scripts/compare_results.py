#!/usr/bin/python3
"""Are two chromasweep databases' results the same, to the last digit?

    scripts/compare_results.py A.sqlite B.sqlite [--experiment NAME]

Every result view and table an analysis reads (the detectability views,
every backprojection's counts, the cluster scores, the summaries and the
rankings with their intervals), each as its rows in one order, compared as
the exact values SQLite holds (a float by its repr, so 0.1 and
0.1000000000000001 differ). Jobs are compared by what they are (node and
coordinates), not by key or by when they ran. Prints one line a view, and
the first differing row of any that differ; exits 1 if any differs, 2 if
one database lacks a view the other has.
"""
import argparse
import hashlib
import sqlite3
import sys

# What a job is, whatever its key: its node and coordinates within the experiment.
VIEWS = [
    ("detectability", None),
    ("detectability_by_colour", None),
    ("detectability_ranking", None),
    ("discriminability", None),
    ("backproject_counts_by_experiment", ["job_key"]),
    ("cluster_scores_by_experiment", ["job_key"]),
    ("convert_summary_by_experiment", ["job_key"]),
    ("render_summary_by_experiment", ["job_key"]),
    ("templates_by_experiment", ["job_key"]),
    ("detectability_confidence", None),
    ("discriminability_confidence", None),
]


def columns(db, view):
    return [r[1] for r in db.execute(f"PRAGMA table_info({view})")]


def has(db, view):
    return db.execute("SELECT count(*) FROM sqlite_schema WHERE name = ?", (view,)).fetchone()[0] > 0


def rows(db, view, drop, experiment):
    cols = [c for c in columns(db, view) if c not in (drop or [])]
    where = " WHERE experiment = ?" if experiment and "experiment" in cols else ""
    sql = f"SELECT {', '.join(cols)} FROM {view}{where} ORDER BY {', '.join(cols)}"
    return cols, db.execute(sql, (experiment,) if where else ())


def digest(cursor):
    h, n = hashlib.sha256(), 0
    for row in cursor:
        h.update(repr(row).encode())
        n += 1
    return h.hexdigest(), n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--experiment")
    args = ap.parse_args()
    dbs = [sqlite3.connect(f"file:{p}?mode=ro", uri=True) for p in (args.a, args.b)]
    status = 0
    for view, drop in VIEWS:
        present = [has(d, view) for d in dbs]
        if not any(present):
            continue
        if not all(present):
            print(f"{view}: only in {args.a if present[0] else args.b}")
            status = max(status, 2)
            continue
        (ca, ra), (cb, rb) = rows(dbs[0], view, drop, args.experiment), rows(dbs[1], view, drop, args.experiment)
        if ca != cb:
            print(f"{view}: columns differ: {ca} / {cb}")
            status = max(status, 1)
            continue
        (da, na), (db_, nb) = digest(ra), digest(rb)
        if da == db_:
            print(f"{view}: {na} rows, identical")
            continue
        status = max(status, 1)
        print(f"{view}: differs ({na} rows / {nb} rows)")
        _, ra = rows(dbs[0], view, drop, args.experiment)
        _, rb = rows(dbs[1], view, drop, args.experiment)
        for x, y in zip(ra, rb):
            if x != y:
                print(f"  first difference:\n    {args.a}: {x}\n    {args.b}: {y}")
                break
    sys.exit(status)


if __name__ == "__main__":
    main()
