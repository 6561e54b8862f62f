#!/usr/bin/env bash
# Run the shared MCAP checker (../shared/tools/mcap_check/ci_check.py) on one gaitlab log.
#
# usage: bash tools/mcap_check_venv.sh FILE.mcap        (run from anywhere; exit 0 = PASS)
#
# The checker needs Rerun and the Python MCAP readers at pinned versions. They are installed
# once into a virtual environment under target/mcap-venv (about 20 s and 0.5 GB) and reused.
# The shared tools directory is ${GAITLAB_SHARED:-../shared}, relative to the repository root.
set -euo pipefail

if [ "$#" -ne 1 ]; then
    echo "usage: $0 FILE.mcap" >&2
    exit 2
fi

if [ ! -f "$1" ]; then
    echo "mcap_check_venv: no such file: $1" >&2
    exit 2
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
file="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
shared="${GAITLAB_SHARED:-../shared}"
case "$shared" in
    /*) ;;
    *) shared="$root/$shared" ;;
esac
checker="$shared/tools/mcap_check/ci_check.py"
if [ ! -f "$checker" ]; then
    echo "mcap_check_venv: checker not found at $checker (set GAITLAB_SHARED)" >&2
    exit 2
fi

venv="$root/target/mcap-venv"
py="$venv/bin/python"
stamp="$venv/.gaitlab-packages"
packages="rerun-sdk==0.41.0 mcap==1.6.0 mcap-ros2-support==0.6.0 mcap-protobuf-support==0.6.0"
if [ ! -x "$py" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$packages" ]; then
    echo "mcap_check_venv: installing $packages into $venv" >&2
    python3 -m venv "$venv"
    # shellcheck disable=SC2086 # the package list is meant to split into words
    "$py" -m pip install --quiet --disable-pip-version-check $packages
    echo "$packages" >"$stamp"
fi

exec "$py" "$checker" "$file"
