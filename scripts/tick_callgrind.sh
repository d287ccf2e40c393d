#!/usr/bin/env bash
# Instructions per controller tick (callgrind), for the three tick set-ups of `ucm bench`:
# the pantograph (2-DOF, analytic), the Panda with constant inertia and with A_n(q) (CRBA
# every tick). Instructions per tick = (Ir of N2 ticks - Ir of N1 ticks) / (N2 - N1), so the
# set-up (URDF parsing, allocation) cancels. Repeatable on a loaded machine, unlike wall time.
#
#   scripts/tick_callgrind.sh                 # this checkout
#   WORKLOADS="panda_model panda_model_2pass" scripts/tick_callgrind.sh   # a choice of workloads
#   CARGO_TARGET_DIR=/x scripts/tick_callgrind.sh   # another target dir (e.g. an old commit's
#                                                   # worktree with the same example copied in)
#
# The workloads are `ucm_bench::{PantographTick, PandaTick}` (`ucm-bench/examples/tick_ir.rs`).
set -euo pipefail

REPO="$(pwd)"
[[ -f "$REPO/ucm-bench/examples/tick_ir.rs" ]] || REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
N1="${N1:-1000}"
N2="${N2:-6000}"
command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
(cd "$REPO" && cargo build --release -q -p ucm-bench --example tick_ir)
BIN="${CARGO_TARGET_DIR:-$REPO/target}/release/examples/tick_ir"

ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null \
    | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'; }
per_tick() { local a b
    a=$(ir "$BIN" "$1" "$N1")
    b=$(ir "$BIN" "$1" "$N2")
    echo $(( (b - a) / (N2 - N1) )); }

printf '| tick (callgrind, Ir per tick) | Ir |\n|---|---:|\n'
for w in ${WORKLOADS:-pantograph panda_const panda_model}; do
    printf '| %s | %s |\n' "$w" "$(per_tick "$w")"
done
