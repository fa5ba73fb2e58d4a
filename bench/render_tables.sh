#!/usr/bin/env bash
# Samples/s and rays/s of `ember render` on the bundled scenes, for both
# backends and 1 and 2 threads, as a Markdown table on stdout. Each
# configuration is rendered RUNS times (default 3), interleaved across
# configurations so load from other processes hits them alike; the table
# shows the median. The figures are those of ember's closing summary
# (render loop only: after scene load and accelerator build).
#
# Usage: bench/render_tables.sh [spp] > table.md
# Env: RUNS (default 3), SCENES (default: cornell bunny mis materials).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
spp="${1:-16}"
runs="${RUNS:-3}"
scenes=(${SCENES:-cornell bunny mis materials})
cargo build --release --quiet
ember=target/release/ember
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

for run in $(seq "$runs"); do
    for scene in "${scenes[@]}"; do
        for accel in embree bvh; do
            for threads in 1 2; do
                log="$tmp/$scene.$accel.$threads.$run"
                "$ember" render "scenes/$scene.toml" --spp "$spp" --accel "$accel" \
                    --threads "$threads" --seed "$run" --no-png --quiet \
                    -o "$tmp/out.exr" 2> "$log" || { cat "$log" >&2; exit 1; }
            done
        done
    done
done

# The summary lines: "  N k samples/s; M M rays/s (...)" — values in k or M.
rate() {  # file, field (1 = samples/s, 2 = rays/s) -> value per second
    awk -v f="$2" '/samples\/s;/ {
        gsub(";", "");
        v1 = $1; u1 = $2; v2 = $4; u2 = $5;
        m["k"] = 1e3; m["M"] = 1e6; m["G"] = 1e9;
        if (f == 1) print v1 * m[u1]; else print v2 * m[u2];
    }' "$1"
}
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }

echo "| scene | accel | threads | k samples/s | M rays/s | 2 threads ÷ 1 |"
echo "| --- | --- | ---: | ---: | ---: | ---: |"
for scene in "${scenes[@]}"; do
    for accel in embree bvh; do
        one=""
        for threads in 1 2; do
            s=$(for run in $(seq "$runs"); do rate "$tmp/$scene.$accel.$threads.$run" 1; done | median)
            r=$(for run in $(seq "$runs"); do rate "$tmp/$scene.$accel.$threads.$run" 2; done | median)
            if [ "$threads" = 1 ]; then one="$s"; ratio=""; else ratio=$(awk -v a="$s" -v b="$one" 'BEGIN {printf "%.2f", a / b}'); fi
            awk -v sc="$scene" -v ac="$accel" -v t="$threads" -v s="$s" -v r="$r" -v q="$ratio" \
                'BEGIN {printf "| %s | %s | %d | %.0f | %.2f | %s |\n", sc, ac, t, s / 1e3, r / 1e6, q}'
        done
    done
done
