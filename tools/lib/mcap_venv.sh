# Sourced by the tools that need the pinned Rerun and Python MCAP readers: makes sure
# $root/target/mcap-venv has them (installed once, about 20 s and 0.5 GB) and sets $py to its
# python. Needs $root (the repository root).
venv="$root/target/mcap-venv"
py="$venv/bin/python"
stamp="$venv/.gaitlab-packages"
packages="rerun-sdk==0.41.0 mcap==1.6.0 mcap-ros2-support==0.6.0 mcap-protobuf-support==0.6.0"
if [ ! -x "$py" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$packages" ]; then
    echo "mcap-venv: installing $packages into $venv" >&2
    python3 -m venv "$venv"
    # shellcheck disable=SC2086 # the package list is meant to split into words
    "$py" -m pip install --quiet --disable-pip-version-check $packages
    echo "$packages" >"$stamp"
fi
