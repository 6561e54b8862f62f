#!/usr/bin/env bash
# gaitlab's Python package: `pip install ./python[test]` into its own virtual environment
# (target/py-venv; maturin builds the extension from PyPI's wheel), then its pytest suite, which
# compares it with the CLI (build the CLI first: cargo build --release).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/target/py-venv"
# The package's build must reuse the test build's dependencies (else CI compiles them twice).
bash "$root/tools/feature_diff.sh"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check "$root/python[test]"
cd "$root"
"$venv/bin/python" -m pytest -q python/tests
