#!/usr/bin/env bash
# The four runs of the hierarchy's ablation (docs/BENCHMARKS.md) on a 64^2,
# 81x81 sample of the default material written by `lobe sample`:
#   default (hierarchy + smoothness), --smooth 0,0,0,0,0, --no-hierarchy, --param fixed
# and the per-channel PCA baseline at the same bytes. Usage:
#
#   bench/fit_ablations.sh BUILD_DIR WORK_DIR [SIZE] [RUNS]
#
# RUNS is a comma list of default,smooth0,nohier,fixed (all by default).
# Each run's trace goes to WORK_DIR/trace-<name>.csv (t, se_ratio_percent, level).
set -euo pipefail
build="${1:?usage: bench/fit_ablations.sh BUILD_DIR WORK_DIR [SIZE] [RUNS]}"
work="${2:?usage: bench/fit_ablations.sh BUILD_DIR WORK_DIR [SIZE] [RUNS]}"
size="${3:-64}"
runs="${4:-default,smooth0,nohier,fixed}"
lobe="$build/app/lobe"
export LOBE_CACHE_DIR="$work/cache"
mkdir -p "$work" "$LOBE_CACHE_DIR"
input="$work/sample$size/btf.lbtf"
[ -f "$input" ] || "$lobe" sample -o "$work/sample$size" --size "$size" >/dev/null
"$lobe" info "$input" >/dev/null
declare -A flags=([default]="" [smooth0]="--smooth 0,0,0,0,0" [nohier]="--no-hierarchy" [fixed]="--param fixed")
IFS=, read -ra list <<<"$runs"
for name in "${list[@]}"; do
  # shellcheck disable=SC2086
  /usr/bin/time -f "$name: %e s wall, peak RSS %M KB" \
    "$lobe" fit "$input" -o "$work/$name.lobe" --report "$work/$name.json" ${flags[$name]} 2>&1 |
    grep -v '^lobe: [0-9.]*s '
  python3 - "$work/$name.json" "$work/trace-$name.csv" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
with open(sys.argv[2], "w") as f:
    f.write("t,se_ratio_percent,level\n")
    for s in r["trace"]:
        f.write(f"{s['t']:.2f},{s['se_ratio_percent']:.4f},{s['level']}\n")
print(f"  SE ratio {r['se_ratio_percent']:.3f} %, fit {r['fit_seconds']:.1f} s")
PY
done
"$lobe" eval "$work/${list[0]}.lobe" --baseline pca | grep PCA
