#!/usr/bin/env bash
# The test command of the README (and of CI): installs dobkit with its `test` extra from a
# freshly built wheel, then runs every check. Needs only Python (with pip) and cargo.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n=== %s\n' "$*"; }

step "build the wheel (maturin via pip, release profile)"
rm -rf dist
python -m pip wheel . --no-deps --wheel-dir dist
wheel=$(ls dist/dobkit-*.whl)

step "install it with the test extra"
python -m pip install "${wheel}[test]"
python -m pip install --force-reinstall --no-deps "$wheel"

step "Rust: format, lint (with and without the python feature), core tests"
cargo fmt --all -- --check
cargo clippy --all-targets -- -D warnings
cargo clippy --all-targets --no-default-features -- -D warnings
cargo test --no-default-features

step "Python: ruff, stubs against the extension module"
python -m ruff check python tests bench tools
python -m mypy.stubtest dobkit._core

step "the wheel in a fresh virtual environment, away from the source tree"
venv=$(mktemp -d)
python -m venv "$venv"
"$venv/bin/python" -m pip install --quiet "$wheel"
(cd "$venv" && "$venv/bin/python" -c "import dobkit, sys; \
G = dobkit.tf([1], [1e-3, 1]); assert G.dcgain() == 1.0; \
assert 'site-packages' in dobkit.__file__, dobkit.__file__; \
print('fresh venv import ok:', dobkit.__version__, dobkit.__file__)")
rm -rf "$venv"

step "pytest: unit, property, interop and notebook tests"
python -m pytest
