#!/usr/bin/env bash
# `chromasweep recommend` as a user runs it (docs/recommend.md):
# - a dataset the project makes itself, written as index PNGs, Pascal VOC
#   palette PNGs, LabelMe JSON and one COCO file (polygons, compressed and
#   uncompressed RLE) of the same masks: every format gives the same results,
#   to the last count;
# - the shipped colorseg-sfu photographs with their index masks and with a
#   COCO file made from them: identical results;
# - cross-validation: no template holds a pixel of a photo it scores (checked
#   on the stored jobs, count by count), folds stay put when photos are added,
#   and a rerun after adding photos computes only what they change;
# - bad annotations, a classes file that disagrees with the masks, an empty
#   folder: exit 2 naming the file and the problem, nothing stored touched.
source "$(dirname "$0")/checks.sh"
bin=$1
src=$(cd "$2" && pwd)
q() { "$bin" query --db "$1" "$2" --format csv | tail -n +2; }
small=(--folds 3 --spaces Lab,rg,HSV --bins 16,32 --progress none)

# ---- one dataset, four formats ------------------------------------------------
"$bin" make-dataset "$d/made" --photos 8 > /dev/null
check "make-dataset writes the four layouts" "[ -f $d/made/coco/annotations.json ] && [ -f $d/made/labelme/images/photo100.json ] && [ -f $d/made/voc/labels/photo100.png ] && [ -f $d/made/png/labels/photo100.png ]"
# The results of a database, with paths cut to file names: what must agree.
results() {
  q "$1" "SELECT space, normalised, bins, colour, images, tp, fp, fn, printf('%.12f', ap) FROM detectability ORDER BY 1, 2, 3, 4"
  q "$1" "SELECT space, normalised, printf('%.12f', silhouette_em), printf('%.12f', silhouette_gt) FROM discriminability ORDER BY 1, 2"
  q "$1" "SELECT replace(json_extract(ej.coords, '\$.image'), rtrim(json_extract(ej.coords, '\$.image'), replace(json_extract(ej.coords, '\$.image'), '/', '')), ''), s.labelled_pixels, s.groups FROM photo_summary s JOIN experiment_jobs ej ON ej.job_key = s.job_key WHERE ej.node = 'photo' ORDER BY 1"
}
for f in png voc labelme coco; do
  out=$("$bin" recommend "$d/made/$f" --out "$d/r-$f" "${small[@]}" 2>&1); st=$?
  check "recommend on the $f layout runs (exit $st) and finds its format" "[ $st = 0 ] && [[ \"\$out\" == *'$f annotations'* ]]"
  results "$d/r-$f/recommend.sqlite" > "$d/$f.txt"
done
check "it prints per class the spaces tied for best by F and by AP, and the advice" "[[ \"\$out\" == *'forklift'*'best by F:'*'best by AP:'*'advice: use '* ]] && [[ \"\$out\" == *'discriminability (EM silhouette'* ]]"
check "it writes the HTML report and names it" "[ -f $d/r-coco/report/index.html ] && [[ \"\$out\" == *'report $d/r-coco/report/index.html'* ]]"
rows=$(wc -l < "$d/png.txt")
for f in voc labelme coco; do
  check "$f gives the index masks' results to the last count ($rows rows: counts, AP, silhouettes, labelled pixels)" "cmp -s $d/png.txt $d/$f.txt"
done
check "the results name the classes of the classes file" "grep -q '^Lab,0,16,forklift,' $d/png.txt && grep -q ',vest,' $d/png.txt && grep -q ',bin,' $d/png.txt"

# One worker or two: the same views and rankings, byte for byte.
"$bin" recommend "$d/made/coco" --out "$d/r-j1" "${small[@]}" --jobs 1 > /dev/null 2>&1
ranked() { q "$1" "SELECT label, measure, subset, scope, printf('%.15g', value), printf('%.15g', lo), printf('%.15g', hi), tied FROM rankings ORDER BY seq"; }
check "one worker gives the two workers' results and rankings, byte for byte" "[ \"\$(results $d/r-j1/recommend.sqlite)\" = \"\$(cat $d/coco.txt)\" ] && [ \"\$(ranked $d/r-j1/recommend.sqlite)\" = \"\$(ranked $d/r-coco/recommend.sqlite)\" ]"

# ---- cross-validation on the stored jobs --------------------------------------
db="$d/r-png/recommend.sqlite"
# Each backprojection's template is its own fold's holdout.
bad=$(q "$db" "SELECT count(*) FROM experiment_jobs b JOIN jobs j ON j.key = b.job_key JOIN experiment_jobs t ON t.job_key = json_extract(j.inputs, '\$[1]') AND t.node = 'template'
               WHERE b.node = 'backproject_cv' AND json_extract(t.coords, '\$.fold') != json_extract(b.coords, '\$.fold')")
paired=$(q "$db" "SELECT count(*) FROM experiment_jobs b JOIN jobs j ON j.key = b.job_key JOIN experiment_jobs t ON t.job_key = json_extract(j.inputs, '\$[1]') AND t.node = 'template' WHERE b.node = 'backproject_cv'")
check "every backprojection ($paired) uses the templates of its own photo's fold" "[ $paired -gt 0 ] && [ $bad = 0 ]"
# A fold's templates hold, class by class, exactly the pixels of the photos in the other folds:
# the template's pixels equal the sum of the other folds' photos' positives (backproject_counts at 16 bins).
mismatch=$(q "$db" "WITH pos AS (SELECT json_extract(ej.coords, '\$.fold') AS fold, json_extract(ej.coords, '\$.mode') AS mode, r.space, r.colour, r.positives
                                 FROM backproject_counts r JOIN experiment_jobs ej ON ej.job_key = r.job_key WHERE ej.node = 'backproject_cv' AND r.bins = 16),
                     tpl AS (SELECT json_extract(ej.coords, '\$.fold') AS fold, json_extract(ej.coords, '\$.mode') AS mode, t.space, t.colour, t.pixels
                                 FROM holdout_templates t JOIN experiment_jobs ej ON ej.job_key = t.job_key WHERE ej.node = 'template')
                SELECT count(*) FROM tpl WHERE tpl.pixels != (SELECT sum(positives) FROM pos WHERE pos.fold != tpl.fold AND pos.mode = tpl.mode AND pos.space = tpl.space AND pos.colour = tpl.colour)")
tpls=$(q "$db" "SELECT count(*) FROM holdout_templates")
check "every fold's template ($tpls of them) holds exactly the other folds' pixels of its class, none of its own photos'" "[ $tpls -gt 0 ] && [ $mismatch = 0 ]"
# And the fold's own photos are what was taken out: the holdout's second input pools exactly them.
own=$(q "$db" "SELECT count(*) FROM experiment_jobs b JOIN jobs j ON j.key = b.job_key JOIN jobs t ON t.key = json_extract(j.inputs, '\$[1]') JOIN jobs f ON f.key = json_extract(t.inputs, '\$[1]')
               WHERE b.node = 'backproject_cv' AND NOT EXISTS (SELECT 1 FROM json_each(f.inputs) WHERE value = json_extract(j.inputs, '\$[0]'))")
check "each scored photo's own conversion is among those its template subtracts" "[ $own = 0 ]"

# ---- adding photos ---------------------------------------------------------------
"$bin" make-dataset "$d/more" --photos 10 > /dev/null   # the same 8 photos, then 2 more
mkdir -p "$d/grow/images" "$d/grow/labels"
for i in 100 101 102 103 104 105 106 107; do cp "$d/more/png/images/photo$i.png" "$d/grow/images/"; cp "$d/more/png/labels/photo$i.png" "$d/grow/labels/"; done
cp "$d/more/png/classes.json" "$d/grow/"
"$bin" recommend "$d/grow" --out "$d/r-grow" "${small[@]}" > /dev/null 2>&1
folds() { q "$d/r-grow/recommend.sqlite" "SELECT json_extract(coords, '\$.image') || ' ' || json_extract(coords, '\$.fold') FROM experiment_jobs WHERE node = 'photo' ORDER BY 1"; }
before=$(folds)
cp "$d/more/png/images/photo108.png" "$d/more/png/images/photo109.png" "$d/grow/images/"; cp "$d/more/png/labels/photo108.png" "$d/more/png/labels/photo109.png" "$d/grow/labels/"
out=$("$bin" recommend "$d/grow" --out "$d/r-grow" "${small[@]}" 2>&1); st=$?
after=$(folds)
check "adding photos moves no photo to another fold" "[ $st = 0 ] && [ \"\$(echo \"\$after\" | grep -v -e photo108 -e photo109)\" = \"\$before\" ]"
ran() { q "$d/r-grow/recommend.sqlite" "SELECT count(*) FROM jobs WHERE stage = '$1' AND run_id = (SELECT max(id) FROM runs)"; }
check "the rerun reads only the 2 new photos ($(ran photo)) and converts and clusters only theirs ($(ran convert), $(ran cluster))" "[ $(ran photo) = 2 ] && [ $(ran convert) = 12 ] && [ $(ran cluster) = 12 ]"

# ---- the shipped photographs: index masks and a COCO file made from them ----------
data="$src/experiments/data/colorseg-sfu"
out=$("$bin" export-annotations "$data" --to coco --out "$d/sfu/annotations.json" 2>&1); st=$?
check "export-annotations writes the shipped masks as COCO RLE" "[ $st = 0 ] && [[ \"\$out\" == *'wrote 20 images'* ]]"
ln -s "$data/images" "$d/sfu/images"
sfu=(--folds 5 --spaces Lab,rg,XYZ --bins 16,64 --progress none)
"$bin" recommend "$data" --out "$d/r-sfu-png" "${sfu[@]}" > "$d/sfu-png.out" 2>&1; st1=$?
"$bin" recommend "$d/sfu" --out "$d/r-sfu-coco" "${sfu[@]}" > "$d/sfu-coco.out" 2>&1; st2=$?
results "$d/r-sfu-png/recommend.sqlite" > "$d/sfu-png.txt"; results "$d/r-sfu-coco/recommend.sqlite" > "$d/sfu-coco.txt"
check "colorseg-sfu through recommend: index masks and the COCO file give identical results ($(wc -l < $d/sfu-png.txt) rows)" "[ $st1 = 0 ] && [ $st2 = 0 ] && cmp -s $d/sfu-png.txt $d/sfu-coco.txt"
check "and the classes are the colour wheel's codes" "grep -q '^Lab,0,16,bg,' $d/sfu-png.txt && grep -q '^Lab,0,16,bg,' $d/sfu-coco.txt"

# ---- bad input: exit 2, the file and the problem, nothing stored touched ------------
cp -r "$d/made/coco" "$d/bad"
good="$d/bad/annotations.json"; cp "$good" "$d/good.json"
edit() { /usr/bin/python3 - "$d/good.json" "$good" "$1" <<'PY'
import json, sys
src, dst, what = sys.argv[1:4]
c = json.load(open(src))
a = c["annotations"]
poly = next(x for x in a if isinstance(x["segmentation"], list))
rle = next(x for x in a if isinstance(x["segmentation"], dict))
if what == "outside": poly["segmentation"][0][0] = 999.5
if what == "rle": rle["segmentation"]["counts"] = [5, 7] if isinstance(rle["segmentation"]["counts"], list) else "52"
if what == "category": poly["category_id"] = 42
if what == "empty": c["annotations"] = [x for x in a if x["image_id"] != 2]
if what == "size": c["images"][0]["width"] = 150
json.dump(c, open(dst, "w"))
PY
}
"$bin" recommend "$d/bad" --out "$d/r-bad" "${small[@]}" > /dev/null 2>&1
sum_before=$(md5sum < "$d/r-bad/recommend.sqlite")
for case in "outside:is outside" "rle:sum" "category:category" "empty:no annotations" "size:150"; do
  what=${case%%:*}; says=${case#*:}
  edit "$what"
  out=$("$bin" recommend "$d/bad" --out "$d/r-bad" "${small[@]}" 2>&1); st=$?
  check "a COCO file with a bad annotation ($what) is exit 2 naming the file, the annotation and the problem" "[ $st = 2 ] && [[ \"\$out\" == *'annotations.json'* ]] && [[ \"\$out\" == *'$says'* ]] && [[ \"\$out\" == *'nothing was run or written'* ]]"
done
check "and the database it was refused beside is untouched" "[ \"\$(md5sum < $d/r-bad/recommend.sqlite)\" = \"$sum_before\" ]"
echo "$out" | head -3
cp -r "$d/made/png" "$d/badclasses"
echo '{"classes": [{"value": 1, "name": "forklift"}, {"value": 2, "name": "vest"}]}' > "$d/badclasses/classes.json"
out=$("$bin" recommend "$d/badclasses" --out "$d/r-badclasses" "${small[@]}" 2>&1); st=$?
check "a classes file that disagrees with the masks is exit 2 naming the mask, the label and a pixel" "[ $st = 2 ] && [[ \"\$out\" == *'labels/photo1'*'.png: label 3 at ('*'declared class (1 forklift, 2 vest)'* ]] && [ ! -e $d/r-badclasses/recommend.sqlite ]"
cp -r "$d/made/labelme" "$d/badlabelme"
sed -i 's/"label": "vest"/"label": "vets"/' "$d/badlabelme/images/photo101.json"
out=$("$bin" recommend "$d/badlabelme" --out "$d/r-badlabelme" "${small[@]}" 2>&1); st=$?
check "a LabelMe label the classes file lacks is exit 2 naming the file, the shape and the label" "[ $st = 2 ] && [[ \"\$out\" == *'photo101.json'*'vets'* ]]"
mkdir -p "$d/empty/images"
out=$("$bin" recommend "$d/empty" --out "$d/r-empty" 2>&1); st=$?
check "an empty dataset folder is exit 2 naming it" "[ $st = 2 ] && [[ \"\$out\" == *'empty/images: no photos here'* ]]"
out=$("$bin" recommend "$d/nowhere" --out "$d/r-nowhere" 2>&1); st=$?
check "a missing dataset folder is exit 2 naming it" "[ $st = 2 ] && [[ \"\$out\" == *'nowhere: no such dataset folder'* ]]"
out=$("$bin" recommend "$d/made/png" --out "$d/r-x" --spaces Lab,HSB 2>&1); st=$?
check "an unknown space is exit 2 naming it" "[ $st = 2 ] && [[ \"\$out\" == *'HSB'* ]]"
out=$("$bin" recommend "$d/made/png" --out "$d/r-x" --bins 16,48 2>&1); st=$?
check "a bin count that does not divide 128 is exit 2" "[ $st = 2 ] && [[ \"\$out\" == *'--bins 48'* ]]"

cp -r "$d/made/png" "$d/mixed"; rm "$d/mixed/classes.json"; cp "$d/made/voc/labels/photo100.png" "$d/mixed/labels/photo100.png"
out=$("$bin" recommend "$d/mixed" --out "$d/r-mixed" 2>&1); st=$?
check "palette and index masks mixed are exit 2 naming one of each (not VOC names for all)" "[ $st = 2 ] && [[ \"\$out\" == *'a mix of palette PNGs (photo100.png, Pascal VOC) and index masks'* ]]"
cp -r "$d/made/labelme" "$d/lmnoclasses"; rm "$d/lmnoclasses/classes.json"
out=$("$bin" recommend "$d/lmnoclasses" --out "$d/r-lmnc" "${small[@]}" 2>&1); st=$?
check "LabelMe without a classes file: one is made from the labels and kept beside the database" "[ $st = 0 ] && grep -q '\"name\": \"forklift\"' $d/r-lmnc/classes.json"
kept=$(md5sum < "$d/r-lmnc/classes.json")
sed -i 's/"label": "vest"/"label": "newlabel"/; 0,/"shape_type": "polygon"/s//"shape_type": "hexagon"/' "$d/lmnoclasses/images/photo102.json"
out=$("$bin" recommend "$d/lmnoclasses" --out "$d/r-lmnc" "${small[@]}" 2>&1); st=$?
check "a refused LabelMe run (a bad shape) leaves the kept classes file as it was" "[ $st = 2 ] && [[ \"\$out\" == *'photo102.json'*'hexagon'* ]] && [ \"\$(md5sum < $d/r-lmnc/classes.json)\" = \"$kept\" ]"
cp -r "$d/made/labelme" "$d/lmempty"; rm "$d/lmempty/classes.json"; sed -i '0,/"label": "[a-z]*"/s//"label": ""/' "$d/lmempty/images/photo101.json"
out=$("$bin" recommend "$d/lmempty" --out "$d/r-lmempty" 2>&1); st=$?
check "an empty LabelMe label is exit 2 naming the file" "[ $st = 2 ] && [[ \"\$out\" == *'photo101.json: label '\"''\"' cannot name a class'* ]] && [ ! -e $d/r-lmempty ]"
man_before=$(md5sum < "$d/r-png/recommend.manifest.json")
echo "not a database" > "$d/notdb.sqlite"
out=$("$bin" recommend "$d/made/png" --db "$d/notdb.sqlite" "${small[@]}" 2>&1); st=$?
check "a --db that is no database is exit 2 and writes no manifest" "[ $st = 2 ] && [ ! -e $d/notdb.manifest.json ]"
out=$("$bin" recommend "$d/made/png" --out "$d/r-png" --train "$d/made/png" --spaces Lab --bins 16 2>&1); st=$?
check "a training folder that is the scored set itself is exit 2: templates would see the photos they score" "[ $st = 2 ] && [[ \"\$out\" == *'this training photo is also scored'* ]]"
printf 'photo100.png\nphoto100.png\n' > "$d/dup.txt"
out=$("$bin" recommend "$d/made/png" --out "$d/r-png" --train "$d/dup.txt" 2>&1); st=$?
check "a training list naming a photo twice is exit 2 naming the line" "[ $st = 2 ] && [[ \"\$out\" == *'dup.txt: line 2: '\"'photo100.png'\"' is listed twice'* ]]"
check "and the refused runs left the manifest beside the database as it was" "[ \"\$(md5sum < $d/r-png/recommend.manifest.json)\" = \"$man_before\" ]"

# ---- the other template protocols ---------------------------------------------------
printf 'photo100.png\nphoto101.png\n# a comment\nphoto102.png\n' > "$d/train.txt"
out=$("$bin" recommend "$d/made/png" --out "$d/r-split" --train "$d/train.txt" --spaces Lab --bins 16 --progress none 2>&1); st=$?
scored=$(q "$d/r-split/recommend.sqlite" "SELECT count(*) FROM experiment_jobs WHERE node = 'photo'")
check "a named training split: templates from the 3 listed photos, the other 5 scored ($scored)" "[ $st = 0 ] && [ $scored = 5 ] && [[ \"\$out\" == *'templates from the 3 photos listed in'* ]]"
# A training folder of its own: its photos read with its own COCO file (the file names are the dataset's too).
"$bin" make-dataset "$d/other" --photos 5 --seed 7 > /dev/null
out=$("$bin" recommend "$d/made/coco" --out "$d/r-trainset" --train "$d/other/coco" --spaces Lab --bins 16 --progress none 2>&1); st=$?
own=$(/usr/bin/python3 -c "import json, sys; n = json.load(open(sys.argv[1]))['nodes']; print(len(n['train_photo']['sweep']['image']) if n['train_photo']['params']['annotations'] == sys.argv[2] else 0)" "$d/r-trainset/recommend.manifest.json" "$(cd $d/other/coco && pwd -P)/annotations.json")
tpl=$(q "$d/r-trainset/recommend.sqlite" "SELECT sum(pixels) FROM pool_templates WHERE space = 'Lab' AND normalised = 0")
labelled=$(q "$d/r-trainset/recommend.sqlite" "SELECT sum(s.labelled_pixels) FROM photo_summary s JOIN experiment_jobs ej ON ej.job_key = s.job_key WHERE ej.node = 'train_photo'")
check "--train DIR: its 5 photos read with its own COCO file ($own), the templates its labelled pixels ($tpl of $labelled)" "[ $st = 0 ] && [ $own = 5 ] && [ $tpl = $labelled ]"
out=$("$bin" recommend "$d/made/png" --out "$d/r-toomany" --max-jobs 10 2>&1); st=$?
check "a run refused at planning (--max-jobs) is exit 2 and creates nothing: no database, manifest or folder" "[ $st = 2 ] && [ ! -e $d/r-toomany ]"
out=$("$bin" recommend "$d/made/png" --out "$d/r-loo" --folds loo --spaces Lab --bins 16 --progress none 2>&1); st=$?
check "leave-one-out: one fold a photo" "[ $st = 0 ] && [[ \"\$out\" == *'leave-one-out cross-validation over the 8 photos'* ]] && [ \$(q $d/r-loo/recommend.sqlite \"SELECT count(DISTINCT json_extract(coords, '\\\$.fold')) FROM experiment_jobs WHERE node = 'photo'\") = 8 ]"
out=$("$bin" submit "$d/r-png/recommend.manifest.json" --db "$d/r-png/recommend.sqlite" --quiet 2>&1); st=$?
check "the manifest written beside the database reruns with submit, all cached" "[ $st = 0 ] && [[ \"\$out\" == *'executed 0,'* ]]"
exit $fail
