#!/usr/bin/env bash
# CI: a short real run of the default scenario, then the shared MCAP checker (Python mcap
# reader with CRCs and ROS 2 decoding, Rerun's importer, rerun rrd verify) on its log.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
out=target/ci-mcap
mkdir -p "$out"
# A 2 s run keeps the pure-Python decode short. Exit code 1 (the robot fell) would still leave
# a valid log, but the default walk must not fall, so any non-zero exit fails CI.
cargo run --release -q -p gaitlab -- run --duration 2 -o "$out/run.mcap" --summary "$out/summary.json"
bash tools/mcap_check_venv.sh "$out/run.mcap"
# The shipped Foxglove / Lichtblick layouts: series enabled, panels titled, every message path
# resolving to numbers in this log (same venv).
target/mcap-venv/bin/python tools/check_layouts.py "$out/run.mcap"
# The measured load at each lift-off (docs/control.md, *Open loop*): the 2 s log has the first
# toe-off; the tool fails on a log in which it finds none.
target/mcap-venv/bin/python tools/liftoff_loads.py "$out/run.mcap"
