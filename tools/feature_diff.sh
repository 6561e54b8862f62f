#!/usr/bin/env bash
# Which shared dependencies the Python package's own build (maturin: `-p gaitlab-py`) would
# compile with other features than the workspace's test build (`cargo test --workspace`)? Each
# one, and every crate above it, would be compiled twice in CI. Prints them and exits 1 if any;
# python/Cargo.toml's unused dependencies at its end are what keeps the list empty.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cargo tree -p gaitlab-py -f "{p} {f}" --prefix none -e normal,build >"$tmp/py.txt"
cargo tree --workspace -f "{p} {f}" --prefix none >"$tmp/ws.txt"
python3 - "$tmp/py.txt" "$tmp/ws.txt" <<'PY'
import sys

def load(path):
    """package "name vX.Y.Z" -> the union of its features over the tree's lines."""
    out = {}
    for line in open(path):
        parts = line.split()
        if len(parts) < 2:
            continue
        feats = [p for p in parts[2:] if not p.startswith("(")]
        out.setdefault(f"{parts[0]} {parts[1]}", set()).update(
            f for f in ",".join(feats).split(",") if f)
    return out

py, ws = load(sys.argv[1]), load(sys.argv[2])
diff = [(k, sorted(py[k] - ws[k]), sorted(ws[k] - py[k]))
        for k in sorted(py) if k in ws and py[k] != ws[k]]
for k, only_py, only_ws in diff:
    print(f"feature_diff: {k}: only in -p gaitlab-py {only_py}, only in --workspace {only_ws}")
if diff:
    print("feature_diff: give python/Cargo.toml these features (see its end)", file=sys.stderr)
    sys.exit(1)
print(f"feature_diff: the {len(py)} packages of -p gaitlab-py have the workspace's features")
PY
