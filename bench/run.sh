#!/usr/bin/env bash
# Side-by-side step benchmark: MuJoCo (Hertz law in a C mjcb_passive callback) vs gaitlab.
# Run by hand from anywhere in the repo:  bash bench/run.sh [options of bench/mujoco/run_mujoco.py]
# Never part of CI. Needs: Python >= 3.11 (the mujoco wheel's minimum), gcc, PyPI access, and for the gaitlab
# side the Rust toolchain. Python packages go into target/bench-venv, never into the system Python.
#
# Environment:
#   MUJOCO_VERSION      mujoco wheel to install (default 4.0.1, the version peers.md measured)
#   PYTHON              interpreter used to create the venv (default python3.11, else python3)
#   BENCH_PLAN          walking plan CSV (t + 12 joint columns) instead of the synthetic one
#   GAITLAB_BENCH_CMD   command that times gaitlab's step (default: auto-detect, see README)
#   SKIP_GAITLAB=1      only run the MuJoCo side
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
OUT="target/bench"
VENV="target/bench-venv"
MUJOCO_VERSION="${MUJOCO_VERSION:-4.0.1}"
prev=""
for arg in "$@"; do
  if [ "$arg" = "-h" ] || [ "$arg" = "--help" ]; then HELP=1; fi
  if [ "$prev" = "--out" ]; then OUT="$arg"; fi
  case "$arg" in --out=*) OUT="${arg#--out=}" ;; esac
  prev="$arg"
done
mkdir -p "$OUT"

# ---- 1. virtual environment with mujoco from PyPI
if [ -z "${PYTHON:-}" ]; then
  if command -v python3.11 >/dev/null 2>&1; then PYTHON=python3.11; else PYTHON=python3; fi
fi
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "bench/run.sh: $PYTHON is missing or older than 3.11 (mujoco $MUJOCO_VERSION needs >= 3.11); set PYTHON=..." >&2
  exit 2
fi
if [ ! -x "$VENV/bin/python" ]; then
  echo "== creating $VENV with $PYTHON"
  "$PYTHON" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import mujoco, sys; sys.exit(mujoco.__version__ != '$MUJOCO_VERSION')" 2>/dev/null; then
  echo "== installing mujoco==$MUJOCO_VERSION into $VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check "mujoco==$MUJOCO_VERSION"
fi

if [ "${HELP:-0}" = 1 ]; then
  sed -n '2,12p' "$0"
  echo
  exec "$VENV/bin/python" bench/mujoco/run_mujoco.py --help
fi

# ---- 2. gaitlab binary (for its bench) and the walking plan
# The walking case replays a joint trajectory open loop. It is the synthetic stepping pattern
# unless BENCH_PLAN names another CSV. `gaitlab plan -o` writes the planner's joints in the same
# format, but replayed open loop (without the harness's walk controller) the default walk falls
# in MuJoCo after about 1 s (docs/performance.md), so it is not used by default.
PLAN_ARGS=()
GAITLAB=""
if [ "${SKIP_GAITLAB:-0}" != 1 ] && command -v cargo >/dev/null 2>&1; then
  echo "== building gaitlab (cargo build --release -p gaitlab)"
  if cargo build --release -p gaitlab 2>"$OUT/cargo_build.log"; then
    GAITLAB="target/release/gaitlab"
  else
    echo "   gaitlab did not build (see $OUT/cargo_build.log); gaitlab side skipped"
  fi
fi
if [ -n "${BENCH_PLAN:-}" ]; then
  PLAN_ARGS=(--plan "$BENCH_PLAN")
fi

# ---- 3. MuJoCo side
echo "== MuJoCo side"
"$VENV/bin/python" bench/mujoco/run_mujoco.py --out "$OUT" "${PLAN_ARGS[@]}" "$@"

# ---- 4. gaitlab side and the ratio
RUST_OUT="$OUT/gaitlab_bench.txt"
rm -f "$RUST_OUT"
# 4a. the like-for-like replay: bench/gaitlab_replay (its own cargo workspace, never in the
# project's workspace or CI) drives sim::Simulation through the same CSVs, gains and law
if [ "${SKIP_GAITLAB:-0}" != 1 ] && command -v cargo >/dev/null 2>&1; then
  echo "== gaitlab side: bench/gaitlab_replay (sim::Simulation replaying the same CSVs)"
  cp Cargo.lock bench/gaitlab_replay/Cargo.lock
  if CARGO_TARGET_DIR="$ROOT/target" cargo build --release --manifest-path bench/gaitlab_replay/Cargo.toml \
      2>"$OUT/replay_build.log"; then
    "$VENV/bin/python" bench/gaitlab_side.py "$OUT/mujoco_results.json" target/release/gaitlab-replay-bench \
      | tee -a "$RUST_OUT"
    # The same replay on the second engine, rapier's multibody (gaitlab's engine before issue
    # 14's round three): before -> after in this one run. Kept out of $RUST_OUT (compare.py
    # compares the default engine with MuJoCo).
    echo "== gaitlab side, second engine (sim.engine = rapier): the same replay"
    BENCH_ENGINE=rapier "$VENV/bin/python" bench/gaitlab_side.py "$OUT/mujoco_results.json" \
      target/release/gaitlab-replay-bench | tee "$OUT/gaitlab_rapier.txt"
  else
    echo "   bench/gaitlab_replay did not build against the current crates (see $OUT/replay_build.log)"
  fi
fi
# 4b. gaitlab's own benchmark command (other figures: planner, closed-loop walk, studies)
if [ "${SKIP_GAITLAB:-0}" = 1 ]; then
  echo "== gaitlab side skipped (SKIP_GAITLAB=1)"
elif [ -n "${GAITLAB_BENCH_CMD:-}" ]; then
  echo "== gaitlab side: $GAITLAB_BENCH_CMD"
  bash -c "$GAITLAB_BENCH_CMD" 2>&1 | tee -a "$RUST_OUT"
elif [ -n "$GAITLAB" ] && "$GAITLAB" bench --help >/dev/null 2>&1; then
  # gaitlab's own bench (planner, default walk, studies); it takes the walking plan only if it
  # says so in its --help
  GB_ARGS=()
  if "$GAITLAB" bench --help 2>&1 | grep -q -- "--plan"; then GB_ARGS=("${PLAN_ARGS[@]}"); fi
  echo "== gaitlab side: $GAITLAB bench ${GB_ARGS[*]}"
  "$GAITLAB" bench "${GB_ARGS[@]}" 2>&1 | tee -a "$RUST_OUT"
elif [ -f crates/sim/benches/step.rs ] && command -v cargo >/dev/null 2>&1; then
  echo "== gaitlab side: cargo bench -p sim --bench step -- --noplot"
  cargo bench -p sim --bench step -- --noplot 2>&1 | tee -a "$RUST_OUT"
else
  echo "== gaitlab side: no 'gaitlab bench' command and no crates/sim/benches/step.rs yet: not measured"
fi
"$VENV/bin/python" bench/compare.py "$OUT/mujoco_results.json" "$RUST_OUT"
