// The write path of a run: finished jobs appended to staging tables in the
// order they finish, and merged into the key-ordered tables in sorted runs.
//
// Keys are random 128-bit hashes and every table a job writes is ordered by
// them (jobs, artifacts, each result table: every view sums its rows in key
// order). Written as they finish, each job's rows land on a random page of
// each B-tree, and every commit writes each page it touched to the log: the
// paper sweep's 0.69 GB half database was written as 29 GB, and a database
// twice the size made the same jobs 7 % slower (docs/benchmarks.md, "Twice the
// lightings: where the extra goes"). Staged, a job's rows are appended to the
// end of plain tables, whose cost does not grow with the database; a merge
// sorts what is staged and inserts it in key order, each page of a table
// written once a merge however many of its rows land there.
//
// What is staged: every job but one with an artifact too large for a page
// (a render: its pixels go to overflow pages, whose cost is their bytes, not
// their place), which is written directly, with its rows. Staging tables,
// in main, made when first written and dropped by the last merge of a run:
//   jobs__staged       the columns of jobs, no key;
//   artifacts__staged  staged_job (its job's rowid in jobs__staged), then the
//                      columns of artifacts, no key;
//   <table>__packed    staged_job, job_key and the job's result rows as one
//                      blob, checked and in key order (db/result_storage.hpp),
//                      no key. A detection's twelve rows are one insert, not
//                      twelve, and a merge sorts jobs, not rows (measured on
//                      the paper sweep: docs/benchmarks.md, "Result rows
//                      staged packed").
// (<table>__staged, a row a row, is what earlier builds staged: a killed
// run of theirs is merged all the same.)
// A merge is one transaction: what is staged goes to the tables as if each
// job had been written there (a job's row replaces the one of its key, its
// artifact likewise, its result rows replace its old ones), and the staging
// tables are emptied. A kill leaves committed staging, merged by the next
// read-write open (Store's constructor), before anything reads the jobs; a
// kill during a merge leaves it as it was. Readers (status, query, report)
// see a run's jobs as each merge commits, not as each job does.
#pragma once

#include <cstdint>
#include <vector>

#include "db/sqlite.hpp"
#include "db/store.hpp"

namespace chromasweep::db {

// The largest artifact staged with its job (bytes); larger ones go straight to artifacts.
inline constexpr std::size_t kLargestStagedArtifact = 2048;

// Whether main holds any staging table (a run's, live or killed).
bool has_staging(Database& d);

// Appends the batch's jobs to the staging tables (those it writes directly,
// to the tables), in the caller's transaction. Returns how many it staged.
std::int64_t stage(Database& d, const std::vector<FinishedJob>& batch, std::int64_t run_id);

// Merges everything staged, in one transaction of its own; drop: the
// staging tables are dropped after (a run's last merge). DbError, with
// nothing changed, for staged rows of a result table main no longer holds.
void merge_staging(Database& d, bool drop);

}  // namespace chromasweep::db
