#!/usr/bin/env bash
# Regenerates the pictures of README.md and docs/ from the current build:
#   docs/images/rerun_walk.png           the default walk at t = 6 s in Rerun (headless)
#   docs/images/rerun_plain.png          the same without the blueprint (`rerun run.mcap`)
#   docs/images/fig7_peak_torque_window.svg  the Fig. 7 study's windowed peak torques
#   docs/images/zmp_top_view.svg, zmp_margin.svg, load_split.svg  the default plan (gaitlab plan --plot)
#
# usage: bash tools/make_pictures.sh     (needs what tools/rerun_screenshot.sh needs)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
cargo build --release -q -p gaitlab
bin=target/release/gaitlab
work=target/pictures
rm -rf "$work"
mkdir -p "$work" docs/images
"$bin" run --duration 6 -o "$work/walk.mcap" --summary "$work/walk.json" >/dev/null
bash tools/rerun_screenshot.sh "$work/walk.mcap" "$work/walk_2x.png" --at-end
# The viewer renders at twice the window size (HiDPI); halve it for the docs.
"$root/target/mcap-venv/bin/python" - "$work/walk_2x.png" docs/images/rerun_walk.png <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
small = im.resize((im.width // 2, im.height // 2), Image.LANCZOS)
# 256 colours keep the dark UI, the plots and the text readable at a third of the bytes.
small.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(sys.argv[2], optimize=True)
PY
# The same walk opened as `rerun walk.mcap` opens it: no blueprint, the viewer's own layout.
bash tools/rerun_screenshot.sh "$work/walk.mcap" "$work/walk_plain_2x.png" --at-end --plain
"$root/target/mcap-venv/bin/python" - "$work/walk_plain_2x.png" docs/images/rerun_plain.png <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
small = im.resize((im.width // 2, im.height // 2), Image.LANCZOS)
small.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(sys.argv[2], optimize=True)
PY
# The stairs and the rough terrain in the middle of their walks: the ground, the planned
# footholds and trunk path, the CoM, the contact forces and the ZMPs.
for s in stairs_up:6 rough_terrain:6; do
  name="${s%%:*}"; t="${s##*:}"
  "$bin" run "scenarios/$name.toml" --duration "$t" -o "$work/$name.mcap" --summary "$work/$name.json" >/dev/null
  bash tools/rerun_screenshot.sh "$work/$name.mcap" "$work/${name}_2x.png" --at-end
  "$root/target/mcap-venv/bin/python" - "$work/${name}_2x.png" "docs/images/rerun_$name.png" <<'PY'
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
small = im.resize((im.width // 2, im.height // 2), Image.LANCZOS)
small.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(sys.argv[2], optimize=True)
PY
done
"$bin" sweep scenarios/sweeps/fig7_foot_clearance.toml -o "$work/fig7" >/dev/null
cp "$work/fig7/peak_torque_window.svg" docs/images/fig7_peak_torque_window.svg
"$bin" plan -o "$work/plan.csv" --plot "$work/plan" >/dev/null
cp "$work/plan/zmp_top_view.svg" "$work/plan/zmp_margin.svg" "$work/plan/load_split.svg" docs/images/
ls -l docs/images
