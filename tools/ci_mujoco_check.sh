#!/usr/bin/env bash
# CI: the second-engine check. A short walk of the default scenario logged at every simulator
# step, then MuJoCo's inverse dynamics on it (tools/mujoco_check/): the base's force residual
# and every joint's torque residual must meet the targets of tools/mujoco_check/README.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out=target/ci-mujoco
mkdir -p "$out"
# 3 s: standing, the first weight shift, the first step with its heel strike.
cargo run --release -q -p gaitlab -- run --duration 3 --every-step -o "$out/walk.mcap" --summary "$out/summary.json"
bash tools/mujoco_check/run.sh "$out/walk.mcap" --json "$out/mujoco_check.json"
