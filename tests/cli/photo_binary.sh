#!/usr/bin/env bash
# Real photographs through the pipeline as a user runs them: a copy of
# experiments/paper-real.json pointed at a folder of their own in the same
# layout (a subset of the shipped set), editing one image reruns only its
# jobs, and bad files (unreadable, mask of another size, a label above 12,
# a missing mask) are errors naming the file with nothing stored lost.
source "$(dirname "$0")/checks.sh"
bin=$1
src=$2   # the source tree
data="$src/experiments/data/colorseg-sfu"
mkdir -p "$d/set/images" "$d/set/labels"
for f in mondrian_8_bit_blocks1 fluorescent_8_bit_paper mondrian_8_bit_macbeth; do
  cp "$data/images/$f.png" "$d/set/images/"; cp "$data/labels/$f.png" "$d/set/labels/"
done
# A copy of the paper manifest, pointed at this folder: the one-line change.
sed -e "s|\"dataset\": \"data/colorseg-sfu\"|\"dataset\": \"$d/set\"|" -e 's/"paper-real"/"my-photos"/' "$src/experiments/paper-real.json" > "$d/m.json"
check "the copy differs from the shipped manifest in the dataset line only (and the name)" "[ \$(diff \"$src/experiments/paper-real.json\" \"$d/m.json\" | grep -c '^>') = 2 ]"
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "the experiment runs on the subset" "[ $st = 0 ]"
photos=$("$bin" query --db "$d/r.sqlite" "SELECT count(*) FROM photo_summary_by_experiment WHERE node = 'photo'" | tail -1)
check "two photos evaluated, the chart left out" "[ \"$photos\" = 2 ]"
groups=$("$bin" query --db "$d/r.sqlite" "SELECT count(DISTINCT colour) FROM templates_by_experiment WHERE node = 'template'" | tail -1)
check "templates for the 9 groups the chart has patches for" "[ \"$groups\" = 9 ]"
ref=$("$bin" query --db "$d/r.sqlite" "SELECT count(DISTINCT colour) FROM templates_by_experiment WHERE node = 'reference_template'" | tail -1)
check "templates for the 10 groups the reference chart serves" "[ \"$ref\" = 10 ]"
out=$("$bin" report --db "$d/r.sqlite" detectability 2>&1); st=$?
check "detectability report for both template sources" "[ $st = 0 ] && [[ \"$out\" == *'node backproject'*'node backproject_reference'* ]]"
out=$("$bin" report --db "$d/r.sqlite" discriminability 2>&1); st=$?
check "discriminability report" "[ $st = 0 ] && [[ \"$out\" == *'2 images'* ]]"

# Editing one image reruns exactly its jobs.
cp "$data/images/mondrian_8_bit_ball.png" "$d/set/images/fluorescent_8_bit_paper.png"
cp "$data/labels/mondrian_8_bit_ball.png" "$d/set/labels/fluorescent_8_bit_paper.png"
plan=$("$bin" plan "$d/m.json" --db "$d/r.sqlite" 2>&1)
check "after editing one photo the plan reruns its photo job only" "[[ \"\$(echo \"\$plan\" | grep -E '^photo ')\" =~ photo\ +photo\ +2\ +1\ +1 ]]"
check "and its 2 normalisations, 42 conversions, 168 + 168 backprojections and 42 clusterings" "[[ \"\$(echo \"\$plan\" | tail -1)\" == *'423 to run'* ]]"
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "the rerun executes just those" "[ $st = 0 ] && [[ \"$out\" == *'executed 423,'* ]]"

# Bad files. Masks written byte by byte (a minimal 8-bit grey PNG).
png() { /usr/bin/python3 - "$@" <<'PY'
import struct, sys, zlib
path, w, h, value = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
raw = b"".join(b"\0" + bytes([value]) * w for _ in range(h))
open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
}
before=$("$bin" query --db "$d/r.sqlite" "SELECT count(*), sum(tp) FROM backproject_counts")
cp "$d/set/images/mondrian_8_bit_blocks1.png" "$d/set/images/z_garbage.png"; echo "not a png" > "$d/set/images/z_garbage.png"; png "$d/set/labels/z_garbage.png" 637 468 0
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "an unreadable image fails its jobs (exit 1), naming the file" "[ $st = 1 ] && [[ \"$out\" == *'z_garbage.png: not a PNG, JPEG, TIFF, BMP, WebP or PNM image'* ]]"
rm "$d/set/images/z_garbage.png" "$d/set/labels/z_garbage.png"
cp "$d/set/images/mondrian_8_bit_blocks1.png" "$d/set/images/z_size.png"; png "$d/set/labels/z_size.png" 100 50 0
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "a mask of another size fails, naming the mask and both sizes" "[ $st = 1 ] && [[ \"$out\" == *'labels/z_size.png: the mask is 100x50, the image 637x468'* ]]"
rm "$d/set/images/z_size.png" "$d/set/labels/z_size.png"
cp "$d/set/images/mondrian_8_bit_blocks1.png" "$d/set/images/z_high.png"; png "$d/set/labels/z_high.png" 637 468 13
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "a label above 12 fails, naming the mask, the label and the pixel" "[ $st = 1 ] && [[ \"$out\" == *'labels/z_high.png: label 13 at (0, 0)'* ]]"
rm "$d/set/labels/z_high.png"
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "a missing mask is refused before anything runs (exit 2), naming the mask" "[ $st = 2 ] && [[ \"$out\" == *'labels/z_high.png'* ]]"
rm "$d/set/images/z_high.png"
check "and the stored results are untouched" "[ \"$before\" = \"\$(\"$bin\" query --db \"$d/r.sqlite\" 'SELECT count(*), sum(tp) FROM backproject_counts')\" ]"
out=$("$bin" submit "$d/m.json" --db "$d/r.sqlite" --quiet 2>&1); st=$?
check "with the bad files gone everything is cached" "[ $st = 0 ] && [[ \"$out\" == *'executed 0,'* ]]"

# Templates from patch rectangles on a chart photo of one's own.
cat > "$d/patches.json" <<JSON
{"experiment": "patches", "nodes": {
  "chart": {"stage": "chart_patches", "params": {"image": "$d/set/images/mondrian_8_bit_macbeth.png", "patches": "r 10 10 20 20; g 40 10 20 20"}},
  "normalise": {"stage": "normalise", "inputs": ["chart"]},
  "convert": {"stage": "convert", "inputs": ["normalise"], "params": {"space": "rg"}},
  "template": {"stage": "template", "inputs": ["convert"]}}}
JSON
out=$("$bin" submit "$d/patches.json" --db "$d/p.sqlite" --quiet 2>&1); st=$?
tpl=$("$bin" query --db "$d/p.sqlite" "SELECT group_concat(colour || ':' || pixels, ' ') FROM (SELECT colour, pixels FROM templates ORDER BY colour)" | tail -1)
check "templates from patch rectangles ($tpl)" '[ $st = 0 ] && [ "$tpl" = "g:400 r:400" ]'
sed -e 's/r 10 10 20 20; g 40 10 20 20/red 10 10 20 20/' "$d/patches.json" > "$d/bad-patches.json"
out=$("$bin" submit "$d/bad-patches.json" --db "$d/p.sqlite" --quiet 2>&1); st=$?
check "an unknown group in the patches is refused naming its JSON path" '[ $st = 2 ] && [[ "$out" == *"/nodes/chart/params/patches"*"unknown colour group '"'"'red'"'"'"* ]]'
exit $fail
