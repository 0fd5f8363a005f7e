#!/usr/bin/env bash
# `make run`: the default example. Until the pipeline lands (issue 3), this is
# the colour library on the study's twelve wheel colours in every space,
# written as a table; it says so, and says where the table is.
set -euo pipefail
build=${1:-build}
bin="$build/chromasweep"
out=results/colour-wheel
mkdir -p "$out"
wheel=(r:254,39,18 or:253,83,8 o:251,153,2 yo:250,188,2 y:254,254,51 gy:208,234,43
       g:102,176,50 bg:3,145,206 b:2,71,254 vb:61,1,164 v:134,1,175 rv:167,25,75)
input=$(for w in "${wheel[@]}"; do echo "${w#*:}" | tr , ' '; done)
table="$out/wheel-colours.tsv"
{
    printf 'colour\tspace\tchannels\n'
    spaces=$("$bin" colour --list | awk '!/^#/ && $1 !~ /'"'"'$/ {print $1}')
    for space in $spaces; do
        for primed in "" "'"; do
            values=$(printf '%s\n' "$input" | "$bin" colour "$space$primed")
            i=0
            while IFS= read -r line; do
                w=${wheel[$i]}
                printf '%s\t%s\t%s\n' "${w%%:*}" "$space$primed" "$line"
                i=$((i + 1))
            done <<< "$values"
        done
    done
} > "$table"
"$bin" colour --list > "$out/spaces.txt"
echo
echo "chromasweep $("$bin" --version): the twelve wheel colours of the study in all 42 spaces."
echo "  table of values:        $table ($(($(wc -l < "$table") - 1)) rows)"
echo "  spaces and exact ranges: $out/spaces.txt"
echo "The pipeline (manifests, cached sweeps, reports) is the next piece of work: see README.md."
