#!/usr/bin/env bash
# Sets up what the non-Rust tests need, idempotently (a few seconds when all
# is there): the virtual environment target/venv with the pinned packages of
# scripts/requirements-test.txt, and Debian's chromium for the browser tests.
# Prints the venv's python on its last line.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/venv
req=scripts/requirements-test.txt
stamp=$venv/.requirements-installed

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" >&2 || {
        echo "error: could not create $venv; install Python 3.9+ with its venv module (Debian: apt-get install -y python3-venv)" >&2
        exit 1
    }
fi
if [ ! -f "$stamp" ] || ! cmp -s "$req" "$stamp"; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2 || {
        echo "error: pip could not install $req into $venv (is PyPI reachable?)" >&2
        exit 1
    }
    cp "$req" "$stamp"
fi

if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then
        echo "installing Debian's chromium for the browser tests" >&2
        (apt-get install -y -q chromium >/dev/null 2>&1 ||
            { apt-get update -q >/dev/null && apt-get install -y -q chromium >/dev/null; }) || {
            echo "error: apt-get could not install chromium; install it with: apt-get install -y chromium" >&2
            exit 1
        }
    else
        echo "error: the browser tests need Debian's chromium; install it as root with: apt-get install -y chromium" >&2
        exit 1
    fi
fi
echo "$PWD/$venv/bin/python"
