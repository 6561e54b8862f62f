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

# shellcheck source=lib/mcap_venv.sh
source "$root/tools/lib/mcap_venv.sh"

exec "$py" "$checker" "$file"
