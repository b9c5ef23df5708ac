#!/usr/bin/env bash
# gvio and a peer VIO binary (BASALT's basalt_vio, built outside the repository) on the same
# ASL/EuRoC sequences, alternating run by run: in each round, for each sequence, every gvio
# configuration and then the peer. Each whole process runs under /usr/bin/time -v (wall,
# CPU = user + system, peak RSS) and `timeout`; each trajectory is scored with
# `gvio eval --align se3` against the sequence's mav0/state_groundtruth_estimate0/data.csv.
# Writes OUT/table.md, OUT/table.csv (medians over rounds), OUT/runs.csv (every run) and
# keeps every run's log, time.txt, trajectory and eval.json under OUT/runs/.
# See docs/pipeline.md, "Side by side with a peer".
set -euo pipefail
usage() {
  cat <<'EOF'
Usage: bench/side_by_side.sh --gvio BIN [--peer BIN] [--peer-config FILE] [--peer-label NAME]
         [--config SPEC]... [--rounds N] [--out DIR] [--timeout S] [--threads N]
         [--max-ate M] [--min-poses FRAC] DATASET...
  --gvio BIN         the gvio binary (e.g. build/bin/gvio)
  --peer BIN         the peer's binary (BASALT's basalt_vio); without it only gvio runs
  --peer-config FILE the peer's VIO config (default: BIN's ../data/euroc_config.json)
  --peer-label NAME  the peer's name in the table (default basalt)
  --config SPEC      a gvio configuration, repeatable (default: default): `default`,
                     `LABEL:key=value;key=value` (overrides, gvio run --set) or
                     `LABEL=PRESET.yaml[:key=value;...]`
  --rounds N         rounds (default 3); the table shows medians over them
  --out DIR          output folder (default side_by_side_out)
  --timeout S        seconds allowed per process (default 600)
  --threads N        the peer's --num-threads (default 2; gvio runs its two threads)
  --max-ate M        an ATE above this is a failure (default 10 m)
  --min-poses FRAC   fewer poses than FRAC x frames is a failure (default 0.5)
EOF
}
die() { echo "side_by_side.sh: error: $*" >&2; exit 2; }

gvio="" peer="" peer_config="" peer_label=basalt out=side_by_side_out
rounds=3 timeout_s=600 threads=2 max_ate=10 min_poses=0.5
configs=() datasets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --gvio) gvio=${2:?}; shift 2 ;;
    --peer) peer=${2:?}; shift 2 ;;
    --peer-config) peer_config=${2:?}; shift 2 ;;
    --peer-label) peer_label=${2:?}; shift 2 ;;
    --config) configs+=("${2:?}"); shift 2 ;;
    --rounds) rounds=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --timeout) timeout_s=${2:?}; shift 2 ;;
    --threads) threads=${2:?}; shift 2 ;;
    --max-ate) max_ate=${2:?}; shift 2 ;;
    --min-poses) min_poses=${2:?}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) usage >&2; die "unknown option '$1'" ;;
    *) datasets+=("$1"); shift ;;
  esac
done
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
helper="$here/side_by_side.py"
[ -n "$gvio" ] || { usage >&2; die "--gvio is required"; }
[ -x "$gvio" ] || die "--gvio $gvio: not an executable file"
gvio=$(realpath "$gvio")
if [ -n "$peer" ]; then
  [ -x "$peer" ] || die "--peer $peer: not an executable file"
  peer=$(realpath "$peer")
  [ -n "$peer_config" ] || peer_config="$(dirname "$peer")/../data/euroc_config.json"
  [ -f "$peer_config" ] || die "--peer-config $peer_config: no such file"
  peer_config=$(realpath "$peer_config")
fi
[ ${#datasets[@]} -gt 0 ] || { usage >&2; die "no DATASET given"; }
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds '$rounds' is not a positive integer"
[[ "$timeout_s" =~ ^[1-9][0-9]*$ ]] || die "--timeout '$timeout_s' is not a positive integer"
[ ${#configs[@]} -gt 0 ] || configs=(default)
[ -x /usr/bin/time ] || die "/usr/bin/time is missing (Debian package 'time')"
for i in "${!datasets[@]}"; do
  d=${datasets[$i]}
  for f in mav0/cam0/data.csv mav0/imu0/sensor.yaml mav0/state_groundtruth_estimate0/data.csv; do
    [ -f "$d/$f" ] || die "$d: no $f (an ASL dataset with ground truth is needed)"
  done
  datasets[$i]=$(realpath "$d")
done

mkdir -p "$out"
out=$(realpath "$out")
: > "$out/runs.tsv"
printf '{"timeout_s": %s, "min_poses": %s, "max_ate_m": %s}\n' "$timeout_s" "$min_poses" \
  "$max_ate" > "$out/limits.json"
ulimit -c 0  # an aborting peer must not leave core files

# The sequence's name in the table: its folder name (disambiguated by its parent when needed).
seq_name() { basename "$1"; }
frames_of() { grep -cv '^#' "$1/mav0/cam0/data.csv" || true; }

# run_timed DIR CMD...: runs CMD in DIR under time -v and timeout; prints its exit status.
run_timed() {
  local dir=$1 rc=0
  shift
  (cd "$dir" && /usr/bin/time -v -o "$dir/time.txt" timeout -k 10 "$timeout_s" "$@") \
    > "$dir/log.txt" 2>&1 || rc=$?
  echo "$rc"
}

# score DIR TRAJ DATASET: gvio eval of one trajectory (errors go to eval.log).
score() {
  local dir=$1 traj=$2 d=$3
  [ -s "$traj" ] || return 0
  "$gvio" eval --gt "$d/mav0/state_groundtruth_estimate0/data.csv" --est "$traj" --align se3 \
    --json "$dir/eval.json" > "$dir/eval.log" 2>&1 || true
}

record() {  # SEQ SYSTEM ROUND DIR FRAMES RC TRAJ
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$@" >> "$out/runs.tsv"
  echo "  $2: exit $6, $(grep -m1 'Elapsed' "$4/time.txt" 2>/dev/null | sed 's/.*: //') wall" >&2
}

run_gvio() {  # SPEC DATASET ROUND
  local spec=$1 d=$2 r=$3 label rest preset="" ov="" args=()
  label=${spec%%[:=]*}
  rest=${spec:${#label}}
  if [ "${rest:0:1}" = "=" ]; then
    rest=${rest:1}
    preset=${rest%%:*}
    if [ "$preset" != "$rest" ]; then ov=${rest#*:}; fi
  elif [ "${rest:0:1}" = ":" ]; then
    ov=${rest:1}
  fi
  [ -n "$label" ] || die "--config '$spec': no label"
  if [ -n "$preset" ]; then
    [ -f "$preset" ] || die "--config '$spec': no preset file $preset"
    args+=(--config "$(realpath "$preset")")
  fi
  local kv kvs=()
  IFS=';' read -ra kvs <<< "$ov"
  for kv in "${kvs[@]}"; do
    if [ -n "$kv" ]; then args+=(--set "$kv"); fi
  done
  local dir="$out/runs/$(seq_name "$d")/gvio-$label/r$r"
  rm -rf "$dir" && mkdir -p "$dir"
  local rc
  rc=$(run_timed "$dir" "$gvio" run --dataset "$d" --out "$dir/out" --quiet "${args[@]}")
  score "$dir" "$dir/out/trajectory.txt" "$d"
  record "$(seq_name "$d")" "gvio $label" "$r" "$dir" "$(frames_of "$d")" "$rc" "$dir/out/trajectory.txt"
}

run_peer() {  # DATASET ROUND
  local d=$1 r=$2
  local dir="$out/runs/$(seq_name "$d")/$peer_label/r$r"
  rm -rf "$dir" && mkdir -p "$dir"
  python3 "$helper" calib "$d" "$dir/calib.json"
  local rc
  rc=$(run_timed "$dir" "$peer" --dataset-path "$d" --cam-calib "$dir/calib.json" \
    --dataset-type euroc --config-path "$peer_config" --show-gui 0 --num-threads "$threads" \
    --save-trajectory tum)
  score "$dir" "$dir/trajectory.txt" "$d"
  record "$(seq_name "$d")" "$peer_label" "$r" "$dir" "$(frames_of "$d")" "$rc" "$dir/trajectory.txt"
}

{
  if [ -n "$peer" ]; then echo "# Side by side: gvio and $peer_label"; else echo "# gvio alone (no peer)"; fi
  echo
  echo "- started $(date -u '+%Y-%m-%d %H:%M:%S UTC') on $(hostname), $(nproc) CPUs;" \
    "load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- gvio: \`$gvio\`${peer:+; peer: \`$peer\` with \`$peer_config\`, --num-threads $threads}"
  echo "- $rounds round(s), round-robin per sequence; configs: ${configs[*]}"
  echo "- whole process under /usr/bin/time -v; ATE: \`gvio eval --align se3\` RMSE against" \
    "mav0/state_groundtruth_estimate0; medians over the successful rounds"
  echo
} > "$out/header.md"
for ((r = 1; r <= rounds; ++r)); do
  for d in "${datasets[@]}"; do
    echo "side_by_side.sh: round $r/$rounds, $(seq_name "$d")" >&2
    for spec in "${configs[@]}"; do run_gvio "$spec" "$d" "$r"; done
    [ -n "$peer" ] && run_peer "$d" "$r"
  done
done
echo "- load at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/header.md"
echo >> "$out/header.md"
python3 "$helper" summarize "$out"
echo "side_by_side.sh: wrote $out/table.md, $out/table.csv, $out/runs.csv" >&2
