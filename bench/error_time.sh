#!/usr/bin/env bash
# Error against run time, ours beside the baselines at equal bytes (docs/BENCHMARKS.md):
# fits INPUT with optimized and fixed parameterization (J = 8, Np = 3), evaluates
# per-channel PCA and the Tucker tensor at the optimized fit's bytes, and plots all
# four with `lobe report`. Usage:
#
#   bench/error_time.sh BUILD_DIR WORK_DIR INPUT NAME "TITLE"
#
# Writes WORK_DIR/NAME-{opt,fixed}.{lobe,json}, NAME-eval.json, and
# docs/plots/NAME-error-time.{svg,png}; prints a table row per run.
set -euo pipefail
build="${1:?usage}" work="${2:?usage}" input="${3:?usage}" name="${4:?usage}" title="${5:?usage}"
lobe="$build/app/lobe"
export LOBE_CACHE_DIR="$work/cache"
mkdir -p "$work" docs/plots
"$lobe" fit "$input" -o "$work/$name-opt.lobe" --report "$work/$name-opt.json" >/dev/null 2>&1
"$lobe" fit "$input" -o "$work/$name-fixed.lobe" --param fixed --report "$work/$name-fixed.json" \
  >/dev/null 2>&1
"$lobe" eval "$work/$name-opt.lobe" --baseline pca,tensor --json >"$work/$name-eval.json"
for ext in svg png; do
  "$lobe" report "$work/$name-opt.json" "$work/$name-fixed.json" \
    "$work/$name-eval.json#/baselines/0" "$work/$name-eval.json#/baselines/1" \
    -o "docs/plots/$name-error-time.$ext" --title "$title" \
    --labels "SRBF optimized,SRBF fixed,PCA (same bytes),Tucker (same bytes)" >/dev/null
done
python3 - "$work" "$name" <<'PY'
import json, sys
work, name = sys.argv[1], sys.argv[2]
for tag in ("opt", "fixed"):
    r = json.load(open(f"{work}/{name}-{tag}.json"))
    print(f"| SRBF {tag} J={r['lobes']} Np={r['variates']} | {r['se_ratio_percent']:.3f} % | "
          f"{r['compression_ratio']:.1f}:1 | {r['bytes_params']} | {r['fit_seconds']:.1f} s |")
e = json.load(open(f"{work}/{name}-eval.json"))
for b in e["baselines"]:
    print(f"| {b['method']} | {b['se_ratio_percent']:.3f} % | {b['compression_ratio']:.1f}:1 | "
          f"{b['bytes']} | {b['seconds']:.1f} s |")
PY
