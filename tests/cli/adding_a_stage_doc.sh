#!/usr/bin/env bash
# docs/adding-a-stage.md is true: every code block it names a file for is
# that file's text, every file in its table exists, and its worked example
# prints what the page shows.
source "$(dirname "$0")/checks.sh"
bin=$1
src=$2
doc="$src/docs/adding-a-stage.md"

out=$(/usr/bin/python3 - "$doc" "$src" <<'PY'
import re, sys, os
doc, src = sys.argv[1], sys.argv[2]
text = open(doc).read()
blocks = re.findall(r"\*\*`([^`]+)`\*\*\n\n```[a-z]*\n(.*?)```\n", text, re.S)
bad = [p for p, code in blocks if not os.path.exists(os.path.join(src, p)) or code not in open(os.path.join(src, p)).read()]
table = text[text.index("## The files, all of them"):text.index("## 1.")]
listed = [p for p in re.findall(r"`((?:stages|pipeline|tests|experiments|docs)/[^`*]+)`", table) if not p.endswith("/")]
missing = [p for p in listed if not os.path.exists(os.path.join(src, p))]
print(len(blocks), ";".join(bad), ";".join(missing))
PY
)
n=$(echo "$out" | cut -d" " -f1); bad=$(echo "$out" | cut -d" " -f2); missing=$(echo "$out" | cut -d" " -f3)
check "the page quotes its files verbatim ($n blocks)" "[ \"$n\" -ge 6 ] && [ -z \"$bad\" ]"
check "every file in its table exists" "[ -z \"$missing\" ]"

cd "$src"
"$bin" submit experiments/exposure.json --db "$d/exposure.sqlite" --quiet > /dev/null 2>&1
"$bin" report --db "$d/exposure.sqlite" clipping > "$d/report.txt" 2>&1
/usr/bin/python3 - "$doc" > "$d/shown.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
print(re.search(r"\*\*output of `chromasweep report --db results/exposure.sqlite clipping`\*\*\n\n```\n(.*?)```", text, re.S).group(1).rstrip("\n"))
PY
sed -i -e :a -e '/^\n*$/{$d;N;ba' -e '}' "$d/report.txt"  # its closing blank line
check "the worked example prints what the page shows" "diff $d/shown.txt $d/report.txt"
"$bin" report --db "$d/exposure.sqlite" --out "$d/page" > "$d/page.txt" 2>&1
check "and its table is on the HTML page" "grep -q 'id=\"exposure-clipping\"' $d/page/index.html && grep -q '<td>clipping_point_320</td><td>90</td>' $d/page/index.html"
out=$("$bin" report --db "$d/exposure.sqlite" clipping --experiment nope 2>&1); st=$?
check "its section's errors are the others'" "[ $st = 2 ] && [[ \"\$out\" == *\"experiment 'nope' has no clipping results\"* ]]"
exit $fail
