#!/usr/bin/env bash
# ctest report.browser: a short simulated run with mapping writes report.html, which
# web/test/report_test.mjs checks in headless Chromium; `gvio view` regenerates the same file
# from the folder; a bench folder's page is checked too. Exit 77 (ctest: skipped) where
# node, Chromium or the npm packages are missing (scripts/setup.sh installs all three).
#   run_report_test.sh GVIO_EXE WORK_DIR
set -euo pipefail
gvio=$1
work=$2
src="$(cd "$(dirname "$0")/../.." && pwd)"
chromium="${GVIO_CHROMIUM:-/usr/bin/chromium}"
command -v node >/dev/null || { echo "SKIP: no node (scripts/setup.sh installs it)"; exit 77; }
[ -x "$chromium" ] || { echo "SKIP: no Chromium at $chromium (scripts/setup.sh installs it)"; exit 77; }
[ -d "$src/web/node_modules/playwright-core" ] ||
  { echo "SKIP: web/node_modules missing (scripts/setup.sh runs npm ci in web/)"; exit 77; }

mkdir -p "$work"
sim="$work/sim_room_6s_seed21"
if [ ! -f "$sim/mav0/cam1/data.csv" ]; then
  rm -rf "$sim.tmp"
  "$gvio" sim --out "$sim.tmp" --duration 6 --seed 21 --threads 2 >/dev/null
  mv "$sim.tmp" "$sim"
fi
run="$work/run"
rm -rf "$run"
"$gvio" run --dataset "$sim" --out "$run" --quiet --set mapping.enabled=true \
  --set pipeline.progress=false >"$work/run.log" 2>&1 || { cat "$work/run.log"; exit 1; }
grep -q "report.html" "$work/run.log" || { echo "gvio run did not write report.html"; cat "$work/run.log"; exit 1; }
node "$src/web/test/report_test.mjs" --html "$run/report.html" --report "$run/report.json" \
  --screenshots "$work/screenshots"

# gvio view rewrites the same page from the folder's files (nothing in it depends on the run).
cp "$run/report.html" "$work/report_from_run.html"
"$gvio" view "$run" >/dev/null
cmp "$run/report.html" "$work/report_from_run.html"
echo "PASS gvio view regenerates report.html byte for byte"

# A bench folder's page (gvio view detects runs.csv); a failed run among them.
bench="$work/bench"
rm -rf "$bench" && mkdir -p "$bench"
cat >"$bench/runs.csv" <<'CSV'
dataset,config,run,success,ate_rmse_m,frames,with_pose,failures,fps,wall_s
room-a,default,0,1,0.0123,601,591,0,20.9,28.7
room-a,s-klt,0,1,0.0098,601,591,0,24.0,25.0
street-b,default,0,1,0.0505,601,590,0,19.5,30.8
street-b,s-klt,0,0,nan,601,120,4,22.1,27.2
CSV
printf '| config | room-a | street-b | mean | success |\n|---|---|---|---|---|\n| default | 0.0123 | 0.0505 | 0.0314 | 100%% |\n| s-klt | 0.0098 | X | 0.0098 | 50%% |\n' >"$bench/table.md"
"$gvio" view "$bench" >/dev/null
node "$src/web/test/report_test.mjs" --html "$bench/report.html" --kind bench --runs "$bench/runs.csv"
