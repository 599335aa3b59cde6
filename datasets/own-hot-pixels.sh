#!/usr/bin/env bash
# How many of a labelled stream's real events come from pixels that behave like hot pixels: the
# question whether the training recordings' own sensor defects, labelled real, teach a model to
# keep hot pixels (docs/generalization.md, step 8).
#
# Two measures over the events labelled real:
#   - isolated: a pixel with at least 10 real events and at least R times as many as its busiest
#     8-neighbour (+1), over the whole stream, for R = 2, 4, 8, 16; and of those, the events of
#     pixels whose net polarity is more than 80 % of their count (one-sided, as a hot pixel is);
#   - one-sided now: the event's pixel's net polarity, decayed with a 100 ms time constant, at
#     least 4, 8, 16, 32 (real against injected noise events).
# Usage: datasets/own-hot-pixels.sh LABELLED_FILE...   (e.g. out/datasets/diverse/davis-mix1.h5)
# Needs build/app/evdenoise; writes nothing but a temporary CSV.
set -euo pipefail
cli=$(cd "$(dirname "$0")/.." && pwd)/build/app/evdenoise
tmp=$(mktemp --suffix .csv)
trap 'rm -f "$tmp"' EXIT
for f in "$@"; do
  "$cli" convert "$f" "$tmp" --to csv >/dev/null
  echo "== $f"
  awk -F, '
    /^#/ || /^t_us/ { next }
    { t = $1; k = $2 "," $3; p = ($4 == 1) ? 1 : -1
      if (k in last) net[k] *= exp(-(t - last[k]) / 100000)
      net[k] += p; last[k] = t; a = net[k] < 0 ? -net[k] : net[k]
      if ($5 == 1) { real++; count[k]++; sum[k] += p; for (th = 4; th <= 32; th *= 2) if (a >= th) now_real[th]++ }
      else { noise++; for (th = 4; th <= 32; th *= 2) if (a >= th) now_noise[th]++ } }
    END {
      if (real == 0) { print "no events labelled real"; exit }
      for (k in count) {
        split(k, xy, ","); busiest = 0
        for (dx = -1; dx <= 1; dx++) for (dy = -1; dy <= 1; dy++)
          if (dx || dy) { q = (xy[1] + dx) "," (xy[2] + dy); if ((q in count) && count[q] > busiest) busiest = count[q] }
        s = sum[k] < 0 ? -sum[k] : sum[k]
        for (r = 2; r <= 16; r *= 2) if (count[k] >= 10 && count[k] >= r * (busiest + 1)) {
          pixels[r]++; events[r] += count[k]; if (s > 0.8 * count[k]) one_sided[r] += count[k] } }
      printf "%d real, %d noise events\n", real, noise
      for (r = 2; r <= 16; r *= 2)
        printf "isolated %2dx: %5d pixels, %5.1f %% of the real events (one-sided: %5.1f %%)\n", r, pixels[r], 100 * events[r] / real, 100 * one_sided[r] / real
      for (th = 4; th <= 32; th *= 2)
        printf "one-sided now, |net| >= %2d: %5.1f %% of the real events, %5.1f %% of the noise\n", th, 100 * now_real[th] / real, noise ? 100 * now_noise[th] / noise : 0 }
  ' "$tmp"
done
