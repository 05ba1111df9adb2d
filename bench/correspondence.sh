#!/usr/bin/env bash
# Lobe correspondence, measured where it shows: texture-space slices of a fitted
# project rendered filter-then-reconstruct (the parameters filtered, then Eq. 8)
# and reconstruct-then-filter (Eq. 8 per texel, then filtered), each against the
# raw data through the same filter (`lobe render --mode raw`). If lobe j means
# the same in neighbouring texels, the two fitted paths agree with each other
# and both are as close to the raw data. Usage:
#
#   bench/correspondence.sh BUILD_DIR PROJECT INPUT WORK_DIR
#
# Per (light, view) pair and per size (4x magnification: bilinear between
# texels; 3/8 of the texture: trilinear between mips): RMS(filter - raw),
# RMS(reconstruct - raw), their ratio, and the share of pixels where the two
# fitted paths differ by more than a quarter of the raw slice's mean value.
# Needs oiiotool (OpenImageIO's tools, installed by packaging/install-deps.sh).
set -euo pipefail
build="${1:?usage: bench/correspondence.sh BUILD_DIR PROJECT INPUT WORK_DIR}"
project="${2:?usage}"
input="${3:?usage}"
work="${4:?usage}"
lobe="$build/app/lobe"
mkdir -p "$work"
size=$("$lobe" info "$input" --json | python3 -c 'import json,sys; r=json.load(sys.stdin); print(r["width"], r["height"])')
read -r W H <<<"$size"
pairs=("45,0 0,0" "60,90 30,270" "15,0 15,180" "75,180 45,0")
sizes=("$((4 * W))x$((4 * H))" "$((3 * W / 8))x$((3 * H / 8))")
printf "%-14s %-14s %-9s %12s %12s %7s %10s\n" light view size rms_filter rms_recon ratio over_quarter
for pair in "${pairs[@]}"; do
  read -r l v <<<"$pair"
  for s in "${sizes[@]}"; do
    for m in filter reconstruct raw; do
      "$lobe" render "$project" --light "$l" --view "$v" --mode "$m" --size "$s" --input "$input" \
        -o "$work/$m.exr" >/dev/null
    done
    # oiiotool --diff exits non-zero when the images differ: its report is what counts.
    rms() { { oiiotool "$1" "$2" --diff 2>&1 || true; } | sed -n 's/.*RMS error = \([0-9.e+-]*\).*/\1/p'; }
    rf=$(rms "$work/filter.exr" "$work/raw.exr")
    rr=$(rms "$work/reconstruct.exr" "$work/raw.exr")
    mean=$(oiiotool "$work/raw.exr" --printstats 2>&1 | sed -n 's/.*Stats Avg: *//p' | head -1 |
      awk '{ print ($1 + $2 + $3) / 3 }')
    thr=$(awk -v m="$mean" 'BEGIN { print 0.25 * m }')
    over=$({ oiiotool --fail "$thr" --failpercent 100 "$work/filter.exr" "$work/reconstruct.exr" --diff 2>&1 || true; } |
      sed -n 's/.* pixels (\([0-9.]*\)%) over .*/\1/p' | tail -1)
    ratio=$(awk -v a="$rf" -v b="$rr" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }')
    printf "%-14s %-14s %-9s %12s %12s %7s %9s%%\n" "$l" "$v" "$s" "$rf" "$rr" "$ratio" "${over:-0}"
  done
done
