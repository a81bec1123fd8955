#!/usr/bin/env bash
# Every test of the project, from a fresh clone: the README's test command,
# and what .ci/run calls after the formatting and lint checks.
#
# It sets up what the tests need, idempotently (quick when already there),
# and never skips a part: a tool that cannot be set up is a failure that
# says how to install it.
set -euo pipefail
cd "$(dirname "$0")/.."

# The Rust tests: the library, the CLI end to end, the allocation tests.
cargo test --release

# What the FMU and MJCF tests run: the spw binary (built by cargo test
# above, rebuilt here in case) and the FMUs' shared library.
cargo build --release --quiet -p spw -p spw-fmu

# The Python package, the FMUs and MJCF, and the HTML report in a browser:
# pytest in target/venv (set up here), over these folders (each must exist).
python=$(scripts/setup-test-env.sh | tail -n 1)
pytest_dirs=(python/tests tests/cosim tests/browser)

# The Python package, built and installed into target/venv (cargo makes it
# quick when nothing changed). maturin is the venv's, hence no build isolation.
PATH="$(dirname "$python"):$PATH" "$python" -m pip install --quiet --disable-pip-version-check \
    --no-build-isolation ./python
# The Python tests compare with the CLI's answers.
cargo build --release --quiet --bin spw
export SPW_BIN="$PWD/target/release/spw"
# One pytest run per folder: each has its own conftest.py.
for dir in "${pytest_dirs[@]}"; do
    "$python" -m pytest -q "$dir"
done
