#!/usr/bin/env bash
# Does a fit depend on rounding? Fits N copies of a generator material whose
# values differ from each other at float rounding (`lobe sample --perturb P`:
# each value times 1 + u 1.2e-7) and prints each fit's SE ratio, then the
# spread (max - min) / median over the N runs. Usage:
#
#   bench/rounding_spread.sh BUILD_DIR WORK_DIR [N] [MATERIAL] [SIZE] [lobe fit flags...]
#
# Defaults: N = 6, MATERIAL = default, SIZE = 32 (the embedded sample's size).
set -euo pipefail
build="${1:?usage: bench/rounding_spread.sh BUILD_DIR WORK_DIR [N] [MATERIAL] [SIZE] [flags...]}"
work="${2:?usage}"
runs="${3:-6}"
material="${4:-default}"
size="${5:-32}"
shift $(( $# >= 5 ? 5 : $# ))
lobe="$build/app/lobe"
mkdir -p "$work"
printf "%-8s %10s %10s\n" perturb se_percent fit_s
results=()
for p in $(seq 1 "$runs"); do
  store="$work/$material-$size-p$p.lbtf"
  [ -f "$store" ] || "$lobe" sample --material "$material" --size "$size" --perturb "$p" -o "$store" >/dev/null
  "$lobe" fit "$store" -o "$work/p$p.lobe" --report "$work/p$p.json" "$@" >/dev/null 2>&1
  read -r se t < <(python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(r["se_ratio_percent"], r["fit_seconds"])' "$work/p$p.json")
  printf "%-8s %10.4f %10.1f\n" "$p" "$se" "$t"
  results+=("$se")
done
python3 - "${results[@]}" <<'PY'
import statistics, sys
v = [float(x) for x in sys.argv[1:]]
m = statistics.median(v)
print(f"median {m:.4f} %  min {min(v):.4f}  max {max(v):.4f}  spread (max - min) / median {100 * (max(v) - min(v)) / m:.2f} %")
PY
