#!/usr/bin/python3
"""What the database's bookkeeping would weigh in other layouts, measured on a real database.

Usage: layout_bytes.py DB --scratch FILE [--json OUT]

Reads DB (read-only) and writes FILE: the largest tables copied as they are
and in candidate layouts, each filled in its key order (so every one is packed
alike, which the database's own tables, filled in job-finishing order, are
not), and prints each one's bytes from SQLite's dbstat beside the bytes the
database holds. The candidates (docs/benchmarks.md, "The floor for 1.5 GB"):

  backproject_counts   as it is: each row repeats its job's 32-digit key and
                       the job's space, normalisation, bins, theta and pixels
                       (the keyed table; a database with numbered rows, which
                       chromasweep now writes, stores the next layout, and
                       its "stored" figure is that of its two tables);
  numbered             the per-job columns once in a per-job table numbered
                       by SQLite's rowid, each row (job number, label, colour,
                       positives, tp, fp, fn, ap);
  numbered, no colour  the same with the colour name left to a per-label table;
  jobs                 as it is; with the key and the input keys as 16-byte
                       blobs (inputs concatenated); numbered (SQLite's rowid),
                       the key a blob with a unique index;
  experiment_jobs      schema 2's, with its index by key (which, the table
                       being WITHOUT ROWID, repeats the node and coordinates;
                       schema 3 has no such index, so its "stored" figure is
                       0 there); with the job a number and the index on that
                       number alone.

Nothing here changes DB; the figures are what a schema change would gain, for
choosing one.
"""
import argparse
import json
import os
import sqlite3


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("db")
    ap.add_argument("--scratch", required=True)
    ap.add_argument("--json")
    args = ap.parse_args()
    if os.path.abspath(args.scratch) == os.path.abspath(args.db):
        raise SystemExit("layout_bytes.py: --scratch must not be the database itself")
    if not os.path.exists(args.db):
        raise SystemExit(f"layout_bytes.py: no database at {args.db}")
    for suffix in ("", "-journal", "-wal", "-shm"):
        if os.path.exists(args.scratch + suffix):
            os.remove(args.scratch + suffix)
    src = sqlite3.connect(f"file:{args.db}?mode=ro", uri=True)
    stored = dict(src.execute("SELECT name, sum(pgsize) FROM dbstat GROUP BY name"))
    src.close()

    s = sqlite3.connect(args.scratch)
    s.execute("PRAGMA journal_mode = OFF")
    s.execute("PRAGMA synchronous = OFF")
    s.execute("ATTACH ? AS src", (f"file:{args.db}?mode=ro",))
    s.create_function("unhex16", 1, lambda h: bytes.fromhex(h) if h is not None else None, deterministic=True)
    s.create_function("keys_blob", 1, lambda t: b"".join(bytes.fromhex(k) for k in json.loads(t)), deterministic=True)
    out = {"stored": {}, "packed": {}}

    def make(ddl, fill, *indexes):
        s.execute(ddl)
        s.execute(fill)
        for i in indexes:
            s.execute(i)
        s.commit()

    # backproject_counts as it is, packed.
    make("CREATE TABLE bp(job_key TEXT NOT NULL, space TEXT, normalised INTEGER, bins INTEGER, theta REAL, colour TEXT, label INTEGER, "
         "pixels INTEGER, positives INTEGER, tp INTEGER, fp INTEGER, fn INTEGER, ap REAL, PRIMARY KEY(job_key, label)) WITHOUT ROWID",
         "INSERT INTO bp SELECT job_key, space, normalised, bins, theta, colour, label, pixels, positives, tp, fp, fn, ap "
         "FROM src.backproject_counts ORDER BY job_key, label")
    # Numbered: per-job columns once; the rows refer to the number.
    make("CREATE TABLE bp_jobs(job INTEGER PRIMARY KEY, job_key TEXT NOT NULL UNIQUE, space TEXT, normalised INTEGER, bins INTEGER, "
         "theta REAL, pixels INTEGER)",
         "INSERT INTO bp_jobs(job_key, space, normalised, bins, theta, pixels) SELECT DISTINCT job_key, space, normalised, bins, theta, pixels "
         "FROM src.backproject_counts ORDER BY job_key")  # per-job columns: one row a job, or the unique key refuses it
    make("CREATE TABLE bp_rows(job INTEGER NOT NULL, label INTEGER, colour TEXT, positives INTEGER, tp INTEGER, fp INTEGER, fn INTEGER, "
         "ap REAL, PRIMARY KEY(job, label)) WITHOUT ROWID",
         "INSERT INTO bp_rows SELECT j.job, r.label, r.colour, r.positives, r.tp, r.fp, r.fn, r.ap FROM src.backproject_counts r "
         "JOIN bp_jobs j ON j.job_key = r.job_key ORDER BY j.job, r.label")
    make("CREATE TABLE bp_rows_nc(job INTEGER NOT NULL, label INTEGER, positives INTEGER, tp INTEGER, fp INTEGER, fn INTEGER, "
         "ap REAL, PRIMARY KEY(job, label)) WITHOUT ROWID",
         "INSERT INTO bp_rows_nc SELECT job, label, positives, tp, fp, fn, ap FROM bp_rows ORDER BY job, label")
    # jobs as it is, and with blobs for keys.
    make("CREATE TABLE jobs(key TEXT PRIMARY KEY, stage TEXT NOT NULL, version TEXT NOT NULL, params TEXT NOT NULL, inputs TEXT NOT NULL, "
         "status TEXT NOT NULL, reason TEXT NOT NULL, error TEXT, started_at REAL, seconds REAL, run_id INTEGER) WITHOUT ROWID",
         "INSERT INTO jobs SELECT key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id FROM src.jobs ORDER BY key")
    make("CREATE TABLE jobs_blob(key BLOB PRIMARY KEY, stage TEXT NOT NULL, version TEXT NOT NULL, params TEXT NOT NULL, inputs BLOB NOT NULL, "
         "status TEXT NOT NULL, reason TEXT NOT NULL, error TEXT, started_at REAL, seconds REAL, run_id INTEGER) WITHOUT ROWID",
         "INSERT INTO jobs_blob SELECT unhex16(key), stage, version, params, keys_blob(inputs), status, reason, error, started_at, seconds, run_id "
         "FROM src.jobs ORDER BY key")
    # experiment_jobs as it is, and numbered.
    make("CREATE TABLE ej(experiment_id INTEGER NOT NULL, node TEXT NOT NULL, coords TEXT NOT NULL, job_key TEXT NOT NULL, stage TEXT NOT NULL, "
         "PRIMARY KEY (experiment_id, node, coords)) WITHOUT ROWID",
         "INSERT INTO ej SELECT experiment_id, node, coords, job_key, stage FROM src.experiment_jobs ORDER BY experiment_id, node, coords",
         "CREATE INDEX ej_by_key ON ej(job_key)")
    # Numbered: SQLite's rowid the job's number, its key unique beside it.
    make("CREATE TABLE job_numbers(job INTEGER PRIMARY KEY, key BLOB NOT NULL UNIQUE, stage TEXT NOT NULL, version TEXT NOT NULL, params TEXT NOT NULL, "
         "inputs BLOB NOT NULL, status TEXT NOT NULL, reason TEXT NOT NULL, error TEXT, started_at REAL, seconds REAL, run_id INTEGER)",
         "INSERT INTO job_numbers(key, stage, version, params, inputs, status, reason, error, started_at, seconds, run_id) "
         "SELECT unhex16(key), stage, version, params, keys_blob(inputs), status, reason, error, started_at, seconds, run_id FROM src.jobs ORDER BY key")
    make("CREATE TABLE ej_num(experiment_id INTEGER NOT NULL, node TEXT NOT NULL, coords TEXT NOT NULL, job INTEGER NOT NULL, stage TEXT NOT NULL, "
         "PRIMARY KEY (experiment_id, node, coords)) WITHOUT ROWID",
         "INSERT INTO ej_num SELECT e.experiment_id, e.node, e.coords, n.job, e.stage FROM src.experiment_jobs e JOIN job_numbers n ON n.key = unhex16(e.job_key) "
         "ORDER BY e.experiment_id, e.node, e.coords",
         "CREATE INDEX ej_num_by_job ON ej_num(job)")

    def b(*names):
        return s.execute(f"SELECT coalesce(sum(pgsize), 0) FROM dbstat WHERE name IN ({','.join('?' * len(names))})", names).fetchone()[0]

    # A database with numbered rows stores backproject_counts in two tables behind a view.
    bp_stored = sum(stored.get(n, 0) for n in ("backproject_counts", "backproject_counts_jobs", "backproject_counts_rows",
                                                "sqlite_autoindex_backproject_counts_jobs_1"))
    rows = int(s.execute("SELECT count(*) FROM bp").fetchone()[0])
    jobs = int(s.execute("SELECT count(*) FROM jobs").fetchone()[0])
    members = int(s.execute("SELECT count(*) FROM ej").fetchone()[0])
    table = [
        ("backproject_counts", "as it is", bp_stored, b("bp"), rows),
        ("", "numbered (per-job table + rows)", None, b("bp_jobs", "sqlite_autoindex_bp_jobs_1", "bp_rows"), rows),
        ("", "numbered, no colour name", None, b("bp_jobs", "sqlite_autoindex_bp_jobs_1", "bp_rows_nc"), rows),
        ("jobs", "as it is", stored.get("jobs", 0), b("jobs"), jobs),
        ("", "keys as 16-byte blobs", None, b("jobs_blob"), jobs),
        ("", "numbered, the keys blobs, unique", None, b("job_numbers", "sqlite_autoindex_job_numbers_1"), jobs),
        ("experiment_jobs", "as it is, with its index by key", stored.get("experiment_jobs", 0) + stored.get("experiment_jobs_by_key", 0), b("ej", "ej_by_key"), members),
        ("", "its index by key alone", stored.get("experiment_jobs_by_key", 0), b("ej_by_key"), members),
        ("", "the job a number, the index on it", None, b("ej_num", "ej_num_by_job"), members),
    ]
    print(f"| table | layout | stored in {os.path.basename(args.db)} | packed | bytes a row |")
    print("|---|---|---:|---:|---:|")
    current = ""
    for name, layout, st, packed, n in table:
        current = name or current
        print(f"| {name} | {layout} | {'' if st is None else f'{st / 1e6:.0f} MB'} | {packed / 1e6:.0f} MB | {packed / max(n, 1):.0f} |")
        out["packed"][f"{current}: {layout}"] = packed
    out["stored"] = stored
    out["rows"] = {"backproject_counts": rows, "jobs": jobs, "experiment_jobs": members}
    out["file"] = os.path.getsize(args.db)
    if args.json:
        json.dump(out, open(args.json, "w"), indent=1)
    s.close()


if __name__ == "__main__":
    main()
