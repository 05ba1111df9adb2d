#!/usr/bin/env bash
# The performance target of hierarchical fitting (docs/BENCHMARKS.md): a
# 256^2-texel, 81x81 UBO2003 folder of the default material, fitted with the
# default settings (J = 8, Np = 3). Usage:
#
#   bench/fit_full.sh BUILD_DIR WORK_DIR [SIZE] [extra lobe fit flags...]
#
# Writes WORK_DIR/ubo<SIZE> once (lobe sample), builds its texel store
# (timed on its own by `lobe info`), then times `lobe fit` with /usr/bin/time
# (wall seconds and peak RSS) and prints the report's figures. A perf profile
# is recorded when PROFILE=1.
set -euo pipefail
build="${1:?usage: bench/fit_full.sh BUILD_DIR WORK_DIR [SIZE] [flags...]}"
work="${2:?usage: bench/fit_full.sh BUILD_DIR WORK_DIR [SIZE] [flags...]}"
size="${3:-256}"
shift $(( $# >= 3 ? 3 : $# ))
lobe="$build/app/lobe"
export LOBE_CACHE_DIR="$work/cache"
mkdir -p "$work" "$LOBE_CACHE_DIR"
input="$work/ubo$size"
if [ ! -d "$input" ]; then
  echo "== sample: $input"
  /usr/bin/time -f "sample: %e s, peak RSS %M KB" "$lobe" sample -o "$input" --layout ubo2003 --size "$size"
fi
echo "== store (lobe info)"
/usr/bin/time -f "info: %e s, peak RSS %M KB" "$lobe" info "$input" >/dev/null
echo "== fit $*"
run=("$lobe" fit "$input" -o "$work/fit$size.lobe" --report "$work/fit$size.json" "$@")
if [ "${PROFILE:-0}" = 1 ]; then
  /usr/bin/time -f "fit: %e s, peak RSS %M KB" perf record -g -o "$work/perf$size.data" "${run[@]}"
  perf report -i "$work/perf$size.data" --no-children --sort symbol -g none 2>/dev/null |
    grep '%' | grep -v '^#' | head -15 | cut -c1-110
else
  /usr/bin/time -f "fit: %e s, peak RSS %M KB" "${run[@]}"
fi
python3 - "$work/fit$size.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(f"SE ratio {r['se_ratio_percent']:.3f} %, fit {r['fit_seconds']:.1f} s, {len(r['trace'])} trace samples")
for l in r["levels"]:
    print(f"  level {l['level']} {l['width']}x{l['height']}: SE {l['se_ratio_percent']:.3f} %, {l['seconds']:.1f} s, {l['passes']} passes")
PY
