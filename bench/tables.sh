#!/usr/bin/env bash
# The paper-style tables on simulated data: simulates a clean room sequence and degraded
# variants of it (same seed, same motion), then runs `gvio bench` with the default
# configuration and every front-end ablation. Heavy (tens of minutes): not part of `make test`.
# Usage: bench/tables.sh [OUT_DIR] [DURATION_S] [RUNS]
set -euo pipefail
out=${1:-bench_tables}
dur=${2:-30}
runs=${3:-1}
gvio=${GVIO:-build/bin/gvio}
mkdir -p "$out/data"
declare -A degr=(
  [clean]=""
  [blur]="blur:0.7"
  [lowlight]="lowlight:0.7"
  [dynamic]="dynamic:0.7"
  [illumination]="illumination:0.7,flicker:0.5"
  [occlusion]="occlusion:0.7"
)
sets=()
for name in clean blur lowlight dynamic illumination occlusion; do
  d="$out/data/room_${name}"
  if [ ! -f "$d/mav0/cam1/data.csv" ]; then
    args=(sim --out "$d" --seed 7 --duration "$dur" --scene room --motion medium)
    [ -n "${degr[$name]}" ] && args+=(--degrade "${degr[$name]}")
    "$gvio" "${args[@]}"
  fi
  sets+=("$d")
done
list=$(IFS=,; echo "${sets[*]}")
"$gvio" bench --datasets "$list" --runs "$runs" --out "$out/results" --configs \
"default,\
s-klt:frontend.stereo.matcher=klt,\
raw-dense:frontend.verifier.mode=none;frontend.covariance.weighting=false,\
+uncertainty:frontend.verifier.mode=uncertainty;frontend.covariance.weighting=false,\
+epipolar:frontend.verifier.mode=uncertainty+epipolar;frontend.covariance.weighting=false,\
+covariance:frontend.verifier.mode=uncertainty+epipolar;frontend.covariance.weighting=true"
