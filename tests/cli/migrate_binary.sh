#!/usr/bin/env bash
# A database whose result table lacks a column this chromasweep declares (as
# one from an earlier version would): readers refuse it naming the table and
# the column, nothing in it changes; `migrate` (or any submit) rebuilds the
# table from the stored artifacts without recomputing a job, and the reports
# then read exactly what they read from the database as it was made.
source "$(dirname "$0")/checks.sh"
bin=$1
fixture=$2

cp "$fixture" "$d/asis.sqlite"
cp "$fixture" "$d/old.sqlite"
/usr/bin/python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('ALTER TABLE cluster_scores DROP COLUMN seed'); c.commit()" "$d/old.sqlite"
before=$(sha256sum "$d/old.sqlite" | cut -d' ' -f1)

out=$("$bin" report --db "$d/asis.sqlite" search 2>&1); st=$?
check "its tables are read as they are" "[ $st = 0 ] && [[ \"\$out\" == *'Visual search'* ]]"
out=$("$bin" migrate --db "$d/asis.sqlite" 2>&1); st=$?
check "migrate steps the schema to version 3 and says so" "[ $st = 0 ] && [[ \"\$out\" == *'schema version 1 -> 3'* ]] && [ \"\$(\"$bin\" query --db $d/asis.sqlite \"SELECT count(*) FROM sqlite_master WHERE tbl_name = 'experiment_jobs' AND type = 'index' AND sql IS NOT NULL\" | tail -1)\" = 0 ]"
check "migrate stores each of its 7 tables anew once (rows kept in key order; the detections numbered), moving the rows" "[ $st = 0 ] && [ \$(echo \"\$out\" | grep -c 'moved by SQL (no artifact read): rows stored by key') = 6 ] && [ \$(echo \"\$out\" | grep -c '^stored backproject_counts anew: 288 rows of 24 jobs moved by SQL (no artifact read): rows numbered') = 1 ]"
out=$("$bin" migrate --db "$d/asis.sqlite" 2>&1); st=$?
check "then it has nothing to migrate" "[ $st = 0 ] && [[ \"\$out\" == *'nothing to do'* ]]"

out=$("$bin" report --db "$d/old.sqlite" discriminability 2>&1); st=$?
check "a report on the old table is refused, naming table, column and the fix" "[ $st = 2 ] && [[ \"\$out\" == *\"result table 'cluster_scores'\"* ]] && [[ \"\$out\" == *\"column 'seed' added\"* ]] && [[ \"\$out\" == *'chromasweep migrate'* ]]"
out=$("$bin" export --db "$d/old.sqlite" --out "$d/x" 2>&1); st=$?
check "so is an export" "[ $st = 2 ] && [[ \"\$out\" == *'cluster_scores'* ]]"
check "and the file is as it was" "[ \"\$(sha256sum $d/old.sqlite | cut -d' ' -f1)\" = $before ]"

out=$("$bin" migrate --db "$d/old.sqlite" 2>&1); st=$?
check "migrate rebuilds the table from the 12 stored artifacts" "[ $st = 0 ] && [[ \"\$out\" == *\"rebuilt cluster_scores from 12 stored artifacts\"* ]] && [[ \"\$out\" == *\"column 'seed' added\"* ]]"
seeds=$("$bin" query --db "$d/old.sqlite" "SELECT count(seed) FROM cluster_scores" | tail -1)
check "the column is back, from the artifacts" "[ \"$seeds\" = 12 ]"
for what in detectability discriminability search; do
    "$bin" report --db "$d/asis.sqlite" $what > "$d/asis-$what.txt" 2>&1
    "$bin" report --db "$d/old.sqlite" $what > "$d/old-$what.txt" 2>&1
done
check "every report reads what it read from the database as made" "cmp -s $d/asis-detectability.txt $d/old-detectability.txt && cmp -s $d/asis-discriminability.txt $d/old-discriminability.txt && cmp -s $d/asis-search.txt $d/old-search.txt && [ -s $d/old-search.txt ]"
"$bin" export --db "$d/asis.sqlite" --out "$d/asis-csv" > /dev/null
"$bin" export --db "$d/old.sqlite" --out "$d/old-csv" > /dev/null
check "and every view exports the same" "diff -r $d/asis-csv $d/old-csv > /dev/null"
out=$("$bin" submit "${fixture%.sqlite}.json" --db "$d/old.sqlite" --quiet 2>&1); st=$?
check "the experiment runs again with every job cached" "[ $st = 0 ] && [[ \"\$out\" == *'executed 0, cached 90'* ]]"

# submit does the same, and says so.
cp "$fixture" "$d/old2.sqlite"
/usr/bin/python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('ALTER TABLE search_trials DROP COLUMN first_in_view'); c.commit()" "$d/old2.sqlite"
out=$("$bin" submit "${fixture%.sqlite}.json" --db "$d/old2.sqlite" --quiet 2>&1); st=$?
check "submit rebuilds an old table first, says so, and recomputes nothing" "[ $st = 0 ] && [[ \"\$out\" == *'chromasweep: rebuilt search_trials from 16 stored artifacts'* ]] && [[ \"\$out\" == *'executed 0, cached 90'* ]]"

# What is not a chromasweep database is refused, and nothing is made beside it.
: > "$d/empty.sqlite"
out=$("$bin" migrate --db "$d/empty.sqlite" 2>&1); st=$?
check "migrate refuses an empty file and leaves it empty" "[ $st = 2 ] && [[ \"\$out\" == *'no chromasweep schema'* ]] && [ ! -s $d/empty.sqlite ] && [ ! -e $d/empty.sqlite.lock ]"
mkdir "$d/adir"
out=$("$bin" migrate --db "$d/adir" 2>&1); st=$?
check "a directory is refused as one, no lock file beside it" "[ $st = 2 ] && [[ \"\$out\" == *'is a directory'* ]] && [ ! -e $d/adir.lock ]"
exit $fail
