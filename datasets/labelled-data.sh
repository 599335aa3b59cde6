#!/usr/bin/env bash
# Rebuilds the project's labelled streams and the README's pictures and KoGTL table:
#   - simulated runs at the paper's four light levels (square trajectory, same scene and seed),
#     KoGTL-labelled with the good-light run's frames and scored against the simulator's truth;
#   - demo-01.aedat4 with 5 Hz/pixel injected shot noise, and KoGTL labels for the two real
#     DAVIS346 recordings that carry APS frames.
# Usage: datasets/labelled-data.sh [OUT_DIR (default out/datasets)] [SECONDS per run (default 2)]
# Needs build/app/evdenoise (scripts/run.sh or scripts/build.sh build) and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
seconds=${2:-2}
cli=build/app/evdenoise
data=../shared/data
mkdir -p "$out" docs/img

echo "| light (lux) | events | real | noise | KoGTL precision of real | KoGTL recall of real |" > "$out/kogtl-table.md"
echo "|---|---|---|---|---|---|" >> "$out/kogtl-table.md"
for lux in 750 300 5 0.15; do
  "$cli" simulate "$out/sim-$lux.h5" --light "$lux" --duration "$seconds" --seed 11 | tee "$out/sim-$lux.log"
  "$cli" label kogtl "$out/sim-$lux.h5" "$out/sim-$lux.kogtl.h5" --frames "$out/sim-750.h5.frames" | tee "$out/sim-$lux.kogtl.log"
  events=$(sed -n 's/.*: \([0-9]*\) events, \([0-9]*\) real, \([0-9]*\) noise.*/\1 \2 \3/p' "$out/sim-$lux.log")
  pr=$(sed -n 's/.*precision of real \([0-9.]*\), recall of real \([0-9.]*\).*/\1 \2/p' "$out/sim-$lux.kogtl.log")
  read -r n r z <<<"$events"
  read -r p c <<<"$pr"
  echo "| $lux | $n | $r | $z | $p | $c |" >> "$out/kogtl-table.md"
done
"$cli" render "$out/sim-750.h5" docs/img/sim-750-labels.png --labels --from 500 --window 20
"$cli" render "$out/sim-0.15.h5" docs/img/sim-0.15-labels.png --labels --from 500 --window 20

"$cli" inject "$data/emlb-demo-davis346/demo-01.aedat4" "$out/demo-01-shot5.h5" --shot-rate 5 --seed 1
"$cli" render "$out/demo-01-shot5.h5" docs/img/demo-01-shot5-labels.png --labels --window 20
for rec in emlb-demo-davis346/demo-01 aestream-davis346/davis; do
  name=$(basename "$rec")
  "$cli" label kogtl "$data/$rec.aedat4" "$out/$name.kogtl.h5"
done
"$cli" render "$out/demo-01.kogtl.h5" docs/img/demo-01-kogtl.png --labels --window 20
echo "[datasets] KoGTL against the simulator's truth:"
cat "$out/kogtl-table.md"
