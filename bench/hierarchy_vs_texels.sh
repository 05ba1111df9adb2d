#!/usr/bin/env bash
# The hierarchy against fitting every texel on its own, per generator material
# (docs/BENCHMARKS.md): on a SIZE^2 sample of each material, the default fit
# and `--no-hierarchy`, one after the other, with their wall times, and the
# per-channel PCA and Tucker baselines at the project's bytes. Usage:
#
#   bench/hierarchy_vs_texels.sh BUILD_DIR WORK_DIR [SIZE] [MATERIALS] [RUNS]
#
# MATERIALS: a comma list (default,fabric,tiles,studs); RUNS: hier, nohier or
# hier,nohier (both). Prints one line per run and, with both runs, the SE ratio
# hier / nohier and the wall-time ratio nohier / hier.
set -euo pipefail
build="${1:?usage: bench/hierarchy_vs_texels.sh BUILD_DIR WORK_DIR [SIZE] [MATERIALS] [RUNS]}"
work="${2:?usage}"
size="${3:-64}"
materials="${4:-default,fabric,tiles,studs}"
runs="${5:-hier,nohier}"
lobe="$build/app/lobe"
mkdir -p "$work"
IFS=, read -ra mats <<<"$materials"
IFS=, read -ra list <<<"$runs"
declare -A flags=([hier]="" [nohier]="--no-hierarchy")
for m in "${mats[@]}"; do
  input="$work/$m$size.lbtf"
  [ -f "$input" ] || "$lobe" sample --material "$m" --size "$size" -o "$input" >/dev/null
  for run in "${list[@]}"; do
    start=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$lobe" fit "$input" -o "$work/$m-$run.lobe" --report "$work/$m-$run.json" ${flags[$run]} \
      >/dev/null 2>&1
    end=$(date +%s.%N)
    python3 - "$work/$m-$run.json" "$m" "$run" "$start" "$end" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
wall = float(sys.argv[5]) - float(sys.argv[4])
levels = " ".join(f"{l['width']}:{l['se_ratio_percent']:.3f}%/{l['seconds']:.1f}s" for l in r.get("levels", []))
print(f"{sys.argv[2]:8} {sys.argv[3]:7} SE {r['se_ratio_percent']:.3f} %  fit {r['fit_seconds']:.1f} s  wall {wall:.1f} s  levels {levels}")
PY
  done
  "$lobe" eval "$work/$m-${list[0]}.lobe" --baseline pca,tensor --json >"$work/$m-baselines.json"
  python3 - "$work/$m-baselines.json" "$m" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
own = r["se_ratio_percent"]
parts = [f"{b['method']} {b['se_ratio_percent']:.3f} % ({b['bytes']} B)" for b in r["baselines"]]
print(f"{sys.argv[2]:8} baselines at {r['bytes_params']} B: " + ", ".join(parts) +
      f"; {sys.argv[2]} fit / PCA {own / r['baselines'][0]['se_ratio_percent']:.2f}")
PY
done
