#!/usr/bin/env bash
# Every output the speed work must keep bit for bit, written from one build, so that two
# builds can be compared with `diff -r`:
#
#   scripts/output_digest.sh BINDIR OUTDIR
#
# BINDIR holds that build's `ucm` and `paper_experiments` (copy them out of
# target/release and target/release/examples). OUTDIR gets the paper experiments' files
# (CSV, JSON, PNG, SVG, summary.md) and `ucm simulate S --json` for the pantograph
# scenarios (with the F/T sensor and the RFOB, with a jittering, dropping or delayed period:
# the kept filter poles), the shipped arms and the Panda `table` variants. Then
#
#   diff -r OUT_A OUT_B      # prints nothing when the two builds agree bit for bit
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 BINDIR OUTDIR" >&2; exit 2; }
B="$(cd "$1" && pwd)"; O="$2"
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rm -rf "$O"; mkdir -p "$O"; O="$(cd "$O" && pwd)"
cd "$REPO"
"$B/paper_experiments" --out "$O/paper" >/dev/null
U="$B/ucm"
run() { local name="$1"; shift; "$U" simulate "$@" --json > "$O/$name.json"; }
for s in exp1 exp2 exp3 planar2_wall panda_table ur5_wall; do run "$s" "$s"; done
run exp1_rfob exp1 --force-source rfob
run exp2_rfob exp2 --force-source rfob
run exp1_jitter exp1 --jitter 0.2
run exp1_drop exp1 --drop-rate 0.05
run exp2_jitter_drop_rfob exp2 --jitter 0.1 --drop-rate 0.02 --force-source rfob
run exp3_delay_jitter exp3 --delay-ticks 2 --jitter 0.1
T=(table --urdf ucm-robots/models/panda.urdf --base panda_link0 --tip panda_link8)
run table "${T[@]}"
run table_position "${T[@]}" --task position
run table_rfob "${T[@]}" --force-source rfob
run table_position_rfob "${T[@]}" --task position --force-source rfob
echo "$(find "$O" -type f | wc -l) files in $O"
