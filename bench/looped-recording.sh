#!/usr/bin/env bash
# A recording repeated N times end to end, each copy's times shifted by the recording's duration,
# written in OUT's format (a labelled IN keeps its labels in a format that holds them, e.g. .h5):
# a long input for timing `evdenoise filter` as users run it (issue 14's 20 M-event file is
# demo-01 looped 64 times).
# Usage: bench/looped-recording.sh IN N OUT   (needs build/app/evdenoise or $EVDENOISE; a temporary CSV
# of about 30 bytes per output event)
set -euo pipefail
cli=${EVDENOISE:-$(cd "$(dirname "$0")/.." && pwd)/build/app/evdenoise}
[ $# -eq 3 ] || { echo "usage: $0 IN N OUT" >&2; exit 2; }
in=$1 n=$2 out=$3
once=$(mktemp --suffix .csv) looped=$(mktemp --suffix .csv)
trap 'rm -f "$once" "$looped"' EXIT
"$cli" convert "$in" "$once" --to csv >/dev/null
# %.0f, not %d: mawk's %d clips 64-bit times.
awk -F, -v n="$n" '/^#/ || /^t_us/ { head[++h] = $0; next } { k++; t[k] = $1; rest[k] = substr($0, length($1) + 2) }
  END { for (i = 1; i <= h; i++) print head[i]; period = t[k] - t[1] + 1
        for (l = 0; l < n; l++) for (i = 1; i <= k; i++) printf "%.0f,%s\n", t[i] + l * period, rest[i] }' "$once" >"$looped"
"$cli" convert "$looped" "$out"
