#!/usr/bin/env bash
# Screenshot of a gaitlab log in a real Rerun viewer, headless (Xvfb + software Vulkan).
#
# usage: bash tools/rerun_screenshot.sh LOG.mcap OUT.png [--at-end] [--size WxH] [--plain]
#
# Converts the log with the gaitlab application id, opens it with the shipped blueprint (side
# panels folded away; --at-end: at the end of the recording instead of its start; --plain: no
# blueprint, the viewer's own layout, as `rerun LOG.mcap` opens it) and writes what the window
# shows. Fails (exit 1) if the viewer writes no picture or reports "No
# transform path" (a 3-D view without its robot). Needs Debian's `xvfb` and
# `mesa-vulkan-drivers` (apt-get install xvfb mesa-vulkan-drivers); the viewer comes from the
# pinned venv target/mcap-venv (created on first use). About 10–20 s on 2 cores.
set -euo pipefail
if [ "$#" -lt 2 ]; then
    sed -n '2,11p' "$0" >&2
    exit 2
fi
log="$1"
out="$2"
shift 2
at_end=()
plain=0
size=1600x1000
while [ "$#" -gt 0 ]; do
    case "$1" in
        --at-end) at_end=(--at-end) ;;
        --size) size="$2"; shift ;;
        --plain) plain=1 ;;
        *) echo "rerun_screenshot: unknown option $1" >&2; exit 2 ;;
    esac
    shift
done
if [ ! -f "$log" ]; then
    echo "rerun_screenshot: no such file: $log" >&2
    exit 2
fi
if ! command -v Xvfb >/dev/null; then
    echo "rerun_screenshot: Xvfb not found: apt-get install xvfb mesa-vulkan-drivers" >&2
    exit 2
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=lib/mcap_venv.sh
source "$root/tools/lib/mcap_venv.sh"
rerun="$venv/bin/rerun"

tmp="$(mktemp -d)"
xvfb_pid=""
cleanup() {
    [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null || true
    rm -rf "$tmp"
}
trap cleanup EXIT

"$rerun" mcap convert "$log" --application-id gaitlab --timeline-type duration -o "$tmp/log.rrd" >"$tmp/convert.txt" 2>&1 ||
    { cat "$tmp/convert.txt" >&2; exit 1; }
"$py" "$root/tools/make_rerun_blueprint.py" "$tmp/view.rbl" --collapsed "${at_end[@]}" >/dev/null

# A free display number, then the X server with the extension the viewer's window needs.
display=99
while [ -e "/tmp/.X11-unix/X$display" ] || [ -e "/tmp/.X$display-lock" ]; do
    display=$((display + 1))
done
Xvfb ":$display" -screen 0 "${size}x24" -extension COMPOSITE >"$tmp/xvfb.txt" 2>&1 &
xvfb_pid=$!
sleep 1
mkdir -p "$tmp/xdg"
out_abs="$(cd "$(dirname "$out")" && pwd)/$(basename "$out")"
rm -f "$out_abs"
# Without --window-size the window asks for 40000 x 40000 px and wgpu fails.
views=(log.rrd view.rbl)
[ "$plain" = 1 ] && views=(log.rrd)
(cd "$tmp" && XDG_RUNTIME_DIR="$tmp/xdg" DISPLAY=":$display" timeout 180 \
    "$rerun" "${views[@]}" --window-size "$size" --screenshot-to "$out_abs") \
    >"$tmp/viewer.txt" 2>&1 || { cat "$tmp/viewer.txt" >&2; exit 1; }
[ -n "${RERUN_SCREENSHOT_LOG:-}" ] && cp "$tmp/viewer.txt" "$RERUN_SCREENSHOT_LOG"
if grep -q "No transform path" "$tmp/viewer.txt"; then
    grep "No transform path" "$tmp/viewer.txt" >&2
    echo "rerun_screenshot: the viewer could not place the robot" >&2
    exit 1
fi
if [ ! -s "$out_abs" ]; then
    cat "$tmp/viewer.txt" >&2
    echo "rerun_screenshot: the viewer wrote no screenshot" >&2
    exit 1
fi
echo "wrote $out ($(stat -c %s "$out_abs") bytes, $size window) from $log"
