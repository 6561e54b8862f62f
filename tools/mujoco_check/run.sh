#!/usr/bin/env bash
# MuJoCo inverse-dynamics check of a gaitlab every-step log (see tools/mujoco_check/README.md).
#
# usage: bash tools/mujoco_check/run.sh LOG.mcap [--urdf PATH] [--json OUT.json]
#                                      [--max-base-force-pct 1.0] [--max-joint-pct 2.0]
#        (run from anywhere; exit 0 = targets met, 1 = targets missed, 2 = bad input)
#
# The checker needs MuJoCo and the Python MCAP readers at pinned versions. They are installed
# once into a virtual environment under target/mujoco-venv and reused (a stamp file records the
# package list; change the list and the next run reinstalls). Needs Python >= 3.11 (the mujoco
# wheel's minimum) and PyPI access on first use.
#
# Environment:
#   PYTHON   interpreter used to create the venv (default python3.11, else python3)
set -euo pipefail

if [ "$#" -lt 1 ]; then
    sed -n '4,5p' "$0" | sed 's/^# //' >&2
    exit 2
fi

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
here="$root/tools/mujoco_check"

venv="$root/target/mujoco-venv"
py="$venv/bin/python"
stamp="$venv/.gaitlab-packages"
packages="mujoco==4.0.1 mcap==1.6.0 mcap-ros2-support==0.6.0 numpy==2.3.5"
if [ ! -x "$py" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$packages" ]; then
    if [ -z "${PYTHON:-}" ]; then
        if command -v python3.11 >/dev/null 2>&1; then PYTHON=python3.11; else PYTHON=python3; fi
    fi
    if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
        echo "mujoco_check: $PYTHON is missing or older than 3.11 (mujoco 4 needs >= 3.11); set PYTHON=..." >&2
        exit 2
    fi
    echo "mujoco_check: installing $packages into $venv" >&2
    "$PYTHON" -m venv "$venv"
    # shellcheck disable=SC2086 # the package list is meant to split into words
    "$py" -m pip install --quiet --disable-pip-version-check $packages
    echo "$packages" >"$stamp"
fi

exec "$py" "$here/id_check.py" "$@"
