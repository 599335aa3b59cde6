#!/usr/bin/env bash
# A recording's own defect pixels labelled noise: a labelled copy of REC in which the events of
# pixels that behave like hot pixels are label 0 and every other event label 1, and beside it
# OUT.defects.csv listing those pixels as `evdenoise inject` lists hot pixels (x,y,rate_hz,polarity).
# A defect pixel: at least 10 events, at least 8 times as many as its busiest 8-neighbour (+1),
# and more than 80 % of them of one polarity (the isolated, one-sided pixels of
# datasets/own-hot-pixels.sh). Left labelled real, a sensor's kHz defects teach a network to
# keep hot pixels (docs/generalization.md, steps 8, 20 and 21).
# Usage: datasets/own-defects.sh REC OUT.h5   (needs build/app/evdenoise or $EVDENOISE)
set -euo pipefail
cli=${EVDENOISE:-$(cd "$(dirname "$0")/.." && pwd)/build/app/evdenoise}
[ $# -eq 2 ] || { echo "usage: $0 REC OUT.h5" >&2; exit 2; }
in=$1 out=$2
once=$(mktemp --suffix .csv) labelled=$(mktemp --suffix .csv)
trap 'rm -f "$once" "$labelled"' EXIT
"$cli" convert "$in" "$once" --to csv >/dev/null
# Two passes over the events: the pixels' counts, then the labels. %.0f, not %d: mawk's %d clips
# 64-bit times.
awk -F, -v list="$out.defects.csv" '
  NR == FNR && /^#/ { head = head $0 "\n" }
  /^#/ || /^t_us/ { next }
  NR == FNR { k = $2 "," $3; count[k]++; net[k] += ($4 == 1 ? 1 : -1)
              if (!seen++) first = $1; last = $1; next }
  !decided { decided = 1; seconds = (last - first) / 1e6; if (seconds <= 0) seconds = 1e-6
    printf "%st_us,x,y,p,label\n", head
    print "x,y,rate_hz,polarity" > list
    for (k in count) {
      split(k, xy, ","); busiest = 0
      for (dx = -1; dx <= 1; dx++) for (dy = -1; dy <= 1; dy++)
        if (dx || dy) { q = (xy[1] + dx) "," (xy[2] + dy); if ((q in count) && count[q] > busiest) busiest = count[q] }
      s = net[k] < 0 ? -net[k] : net[k]
      if (count[k] >= 10 && count[k] >= 8 * (busiest + 1) && s > 0.8 * count[k]) {
        defect[k] = 1; printf "%s,%.6g,%s\n", k, count[k] / seconds, (net[k] > 0 ? "on" : "off") > list } } }
  { printf "%.0f,%s,%s,%s,%d\n", $1, $2, $3, $4, !(($2 "," $3) in defect) }
' "$once" "$once" >"$labelled"
"$cli" convert "$labelled" "$out" >/dev/null
echo "$in -> $out: $(($(wc -l <"$out.defects.csv") - 1)) defect pixels labelled noise"
