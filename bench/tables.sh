#!/usr/bin/env bash
# The paper-style tables on simulated data: simulates a clean room sequence and one degraded
# variant per simulator degradation (same seed, same motion), then runs `gvio bench` with the
# default configuration and every front-end ablation. Heavy (tens of minutes): not part of
# `make test`.
# Usage: bench/tables.sh [OUT_DIR] [DURATION_S] [RUNS]
# Environment:
#   GVIO=path        the gvio binary (default build/bin/gvio)
#   SEEDS="7 8"      simulator seeds; one set of sequences per seed (default 7)
#   NAMES="clean blur"  which sequences (default: clean and all eight degradations)
#   CONFIGS="default,s-klt"  which config rows, by label (default: all)
#   EXTRA="k=v;k=v"  overrides appended to every config (e.g. backend.solver.max_time_s=10)
set -euo pipefail
out=${1:-bench_tables}
dur=${2:-30}
runs=${3:-1}
gvio=${GVIO:-build/bin/gvio}
seeds=${SEEDS:-7}
names=${NAMES:-clean blur dynamic lowlight illumination flicker exposure occlusion lowtexture}
mkdir -p "$out/data"
declare -A degr=(
  [clean]=""
  [blur]="blur:0.7"
  [dynamic]="dynamic:0.7"
  [lowlight]="lowlight:0.7"
  [illumination]="illumination:0.7"
  [flicker]="flicker:0.7"
  [exposure]="exposure:0.7"
  [occlusion]="occlusion:0.7"
  [lowtexture]="lowtexture:0.7"
)
sets=()
for seed in $seeds; do
  for name in $names; do
    [ -n "${degr[$name]+x}" ] || { echo "tables.sh: unknown sequence '$name'" >&2; exit 2; }
    d="$out/data/room_${name}_s${seed}"
    if [ ! -f "$d/mav0/cam1/data.csv" ]; then
      args=(sim --out "$d" --seed "$seed" --duration "$dur" --scene room --motion medium)
      [ -n "${degr[$name]}" ] && args+=(--degrade "${degr[$name]}")
      "$gvio" "${args[@]}"
    fi
    sets+=("$d")
  done
done
all=(
  "default:"
  "s-klt:frontend.stereo.matcher=klt"
  "raw-dense:frontend.verifier.mode=none;frontend.covariance.weighting=false"
  "+uncertainty:frontend.verifier.mode=uncertainty;frontend.covariance.weighting=false"
  "+epipolar:frontend.verifier.mode=uncertainty+epipolar;frontend.covariance.weighting=false"
  "+covariance:frontend.verifier.mode=uncertainty+epipolar;frontend.covariance.weighting=true"
)
cfgs=()
for c in "${all[@]}"; do
  label=${c%%:*}
  [ -n "${CONFIGS:-}" ] && [[ ",$CONFIGS," != *",$label,"* ]] && continue
  ov=${c#*:}
  [ -n "${EXTRA:-}" ] && ov=${ov:+$ov;}$EXTRA
  cfgs+=("$label${ov:+:$ov}")
done
[ ${#cfgs[@]} -gt 0 ] || { echo "tables.sh: CONFIGS selects no config" >&2; exit 2; }
list=$(IFS=,; echo "${sets[*]}")
cfglist=$(IFS=,; echo "${cfgs[*]}")
echo "tables.sh: $gvio bench --datasets $list --runs $runs --out $out/results --configs $cfglist" >&2
"$gvio" bench --datasets "$list" --runs "$runs" --out "$out/results" --configs "$cfglist"
