#!/usr/bin/env bash
# build/chromasweep render: writes the image, labels and depth; bad scenes exit 2 naming the pointer.
source "$(dirname "$0")/checks.sh"
bin=$1
src=$2
"$bin" render --scene "$src/experiments/scenes/study-spheres.json" --out "$d/i.png" --labels "$d/l.png" --depth "$d/z.tiff" > "$d/out" 2>&1
check "render exits 0" "[ $? = 0 ]"
check "image, labels and depth written" "[ -s $d/i.png ] && [ -s $d/l.png ] && [ -s $d/z.tiff ]"
check "reports its rays" "grep -q 'rays in' $d/out"
"$bin" render --study cube --camera 3 --lighting 77 --width 320 --height 256 --save-scene "$d/cube.json" --out "$d/study.png" > /dev/null 2>&1
check "--save-scene writes the study scene" "[ -s $d/cube.json ]"
"$bin" render --scene "$d/cube.json" --threads 2 --out "$d/saved.png" > /dev/null 2>&1
check "the saved scene on 2 threads renders the same bytes as --study" "cmp -s $d/study.png $d/saved.png"
out=$("$bin" render --study cube --threads 0 --out "$d/x.png" 2>&1); st=$?
check "--threads 0 exits 2" "[ $st = 2 ] && [[ \"$out\" == *'--threads'* ]]"
echo '{"primitives": [{"shape": "sphere", "colour": "purple"}]}' > "$d/bad.json"
out=$("$bin" render --scene "$d/bad.json" --out "$d/x.png" 2>&1); st=$?
check "bad colour exits 2" "[ $st = 2 ]"
check "bad colour names the pointer" "[[ \"$out\" == *'/primitives/0/colour: unknown colour group'* ]]"
out=$("$bin" render --scene "$d/none.json" --out "$d/x.png" 2>&1); st=$?
check "missing scene exits 2" "[ $st = 2 ] && [[ \"$out\" == *'cannot read the scene file'* ]]"
check "nothing written on error" "[ ! -e $d/x.png ]"
exit $fail
