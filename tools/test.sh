#!/usr/bin/env bash
# The test command of the README (and of CI). It builds a fresh virtual environment from the
# machine's python3, installs the freshly built wheel with its `test` extra into it and runs every
# check inside it, so that no package this machine happens to have can change the result.
# Needs only python3 (with pip and venv) and cargo. DOBKIT_TEST_VENV=dir keeps the venv there
# (it is still emptied first); by default it lives in a temporary folder removed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."

# each step says when it starts, in seconds since the command began (the log is the profile)
step() { printf '\n=== [%4d s] %s\n' "$SECONDS" "$*"; }

if [[ -n ${DOBKIT_TEST_VENV:-} ]]; then
    venv=$DOBKIT_TEST_VENV
    rm -rf "$venv"
else
    venv=$(mktemp -d -t dobkit-test-venv.XXXXXX)
    trap 'rm -rf "$venv"' EXIT
fi

step "a fresh virtual environment from $(command -v python3) ($(python3 --version))"
python3 -m venv "$venv"
py="$venv/bin/python"
"$py" -m pip install --quiet --upgrade pip
# Everything below runs inside the venv: its python, ruff, jupyter kernel, stubtest.
export PATH="$venv/bin:$PATH"
export VIRTUAL_ENV="$venv"
unset PYTHONPATH PYTHONHOME
# The notebooks' "python3" kernel is the venv's, whatever kernelspecs the user has.
export JUPYTER_PREFER_ENV_PATH=1
export PYTHONNOUSERSITE=1

step "build the wheel (maturin via pip, release profile)"
rm -rf dist
"$py" -m pip wheel . --no-deps --wheel-dir dist
wheel=$(ls dist/dobkit-*.whl)

step "install it with the test extra (and nothing else)"
"$py" -m pip install "${wheel}[test]"
"$py" -m pip list --format=freeze | sed 's/^/    /'

step "Rust: format, lint (with and without the python feature)"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy --workspace --all-targets --no-default-features -- -D warnings
step "Rust: the core's tests, the API docs"
cargo test --workspace --no-default-features
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

step "Python: ruff (lint and format), mypy, stubs against the extension module"
"$py" -m ruff check python tests bench tools docs
"$py" -m ruff format --check python tests bench tools docs
"$py" -m mypy
"$py" -m mypy.stubtest dobkit._core
# the stub's docstrings are the extension's (tools/stub_docs.py writes them)
"$py" tools/stub_docs.py --check

step "the installed wheel is the one under test, not the source tree"
(cd "$venv" && "$py" -c "import dobkit; \
G = dobkit.tf([1], [1e-3, 1]); assert G.dcgain() == 1.0; \
assert dobkit.__file__.startswith('$venv'), dobkit.__file__; \
print('venv import ok:', dobkit.__version__, dobkit.__file__)")

# The notebooks run once, in pytest (tests/test_notebooks.py): the site renders them without
# executing them again (the pages' own code cells still run; docs/conf.py).
step "docs: the Sphinx site, warnings (and broken references) as errors"
"$py" -m sphinx -W -n --keep-going -E -q -b html -t tutorials_executed_elsewhere docs docs/_build/html

step "pytest: unit, property, interop and notebook tests"
# one worker per core (pytest-xdist); every test is independent of the others
"$py" -m pytest -n auto --durations=15

step "done"
