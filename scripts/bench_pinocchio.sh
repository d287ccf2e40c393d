#!/usr/bin/env bash
# Side-by-side benchmark: Pinocchio (C++, the pip build) and ucm on the same URDF chain
# (ucm-robots/models/panda.urdf, panda_link0 -> panda_link8), the same random states, timed
# the same way, in one run. Prints a table with the ratios and checks agreement to 1e-9.
#
#   scripts/bench_pinocchio.sh              # ROUNDS=2 rounds of (Pinocchio, then ucm)
#   scripts/bench_pinocchio.sh --callgrind  # instruction counts per call (valgrind)
#
# Needs Pinocchio's C++ headers and libraries from pip:
#   python3 -m pip install pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers
# (in a venv: PYTHON=/path/to/venv/bin/python scripts/bench_pinocchio.sh). Environment:
#   PYTHON   the interpreter that has `pin` installed (default python3)
#   CONFIGS  random states (default 1000)     BATCHES  batches (default 31)
#   ROUNDS   alternating rounds (default 2)   OUT      scratch directory (default target/pinocchio)
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-python3}"
CONFIGS="${CONFIGS:-1000}"
BATCHES="${BATCHES:-31}"
ROUNDS="${ROUNDS:-2}"
OUT="${OUT:-$REPO/target/pinocchio}"
URDF="$REPO/ucm-robots/models/panda.urdf"
TIP=panda_link8
mkdir -p "$OUT"

PREFIX="$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix"
if [[ ! -f "$PREFIX/include/pinocchio/algorithm/crba.hpp" || ! -d "$PREFIX/include/eigen3" ]]; then
    echo "Pinocchio's C++ headers are not under $PREFIX." >&2
    echo "Install them: $PYTHON -m pip install pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers" >&2
    exit 1
fi

# Pinocchio's program. The defines are those Pinocchio's own build sets; no -march=native
# (Eigen's alignment would then differ from the prebuilt library's and the program crashes).
BIN="$OUT/bench_pinocchio"
SRC="$REPO/scripts/bench_pinocchio.cpp"
if [[ ! -x "$BIN" || "$SRC" -nt "$BIN" ]]; then
    echo "building $BIN (about 1.5 minutes)..." >&2
    ${CXX:-g++} -O3 -std=c++17 -DNDEBUG \
        -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
        -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
        -DBOOST_FUSION_INVOKE_FUNCTION_OBJECT_MAX_ARITY=12 \
        -DBOOST_FUSION_INVOKE_PROCEDURE_MAX_ARITY=12 \
        -I"$PREFIX/include" -I"$PREFIX/include/eigen3" -I"$PREFIX/include/urdfdom_headers" \
        -I"$PREFIX/include/urdfdom" \
        "$SRC" -o "$BIN" -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib" \
        -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lconsole_bridge \
        -lboost_filesystem -lboost_serialization
fi

# ucm's side (release build of the example).
(cd "$REPO" && cargo build --release --locked -q -p ucm-bench --example vs_pinocchio)
UCM="$REPO/target/release/examples/vs_pinocchio"
JSON="$OUT/pinocchio.json"

if [[ "${1:-}" == "--callgrind" ]]; then
    command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
    # Small state set; instructions per call = (Ir with 11 passes - Ir with 1 pass) / (10 N),
    # so start-up (URDF and JSON parsing) cancels.
    N=200
    "$BIN" "$URDF" "$TIP" "$N" 1 "$JSON" >/dev/null
    ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'; }
    pin_ir() { local a b
        a=$(ir "$BIN" "$URDF" "$TIP" "$N" 1 "$JSON" "$1")
        b=$(ir "$BIN" "$URDF" "$TIP" "$N" 11 "$JSON" "$1")
        echo $(( (b - a) / (10 * N) )); }
    ucm_ir() { local a b
        a=$(ir "$UCM" "$JSON" 1 "$1")
        b=$(ir "$UCM" "$JSON" 11 "$1")
        echo $(( (b - a) / (10 * N) )); }
    printf '| instructions per call (callgrind) | Pinocchio | ucm |\n|---|---:|---:|\n'
    printf '| CRBA | %s (LOCAL), %s (WORLD) | %s |\n' "$(pin_ir crba_local)" "$(pin_ir crba)" "$(ucm_ir crba)"
    printf '| RNEA | %s | %s |\n' "$(pin_ir rnea)" "$(ucm_ir rnea)"
    printf '| frame Jacobian (FK + J) | %s | %s |\n' "$(pin_ir jacobian)" "$(ucm_ir jacobian)"
    printf '| Panda tick with A_n(q) | | %s |\n' "$(ucm_ir tick)"
    printf '| pantograph tick | | %s |\n' "$(ucm_ir pantograph)"
    exit 0
fi

status=0
for round in $(seq 1 "$ROUNDS"); do
    echo "== round $round of $ROUNDS ($(date -u +%H:%M:%S) UTC, load $(cut -d' ' -f1-3 /proc/loadavg))"
    "$BIN" "$URDF" "$TIP" "$CONFIGS" "$BATCHES" "$JSON"
    "$UCM" "$JSON" "$BATCHES" || status=$?
done
exit $status
