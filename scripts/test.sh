#!/usr/bin/env bash
# Runs every test: installs what the tests need, builds once (the release profile is shared by
# `cargo test --release` and the wheel), then the Rust tests and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
# The reference material (shared/) sits beside the repository. A clone made elsewhere (a
# temporary CI checkout) finds it beside the checkout it was cloned from; MISC3D_SHARED, when
# set, wins. The tests fail (never skip) if it is missing.
if [ -z "${MISC3D_SHARED:-}" ] && [ ! -d ../shared/reference ]; then
    origin=$(git config --get remote.origin.url || true)
    if [ -n "$origin" ] && [ -d "$origin/../shared/reference" ]; then
        MISC3D_SHARED=$(cd "$origin/../shared" && pwd)
        export MISC3D_SHARED
    fi
fi
bash scripts/install-system-deps.sh
python3 -m pip install -q --disable-pip-version-check ".[test]"
cargo test --workspace --release -- --test-threads=1
# Run pytest from outside the source tree so the installed package is what gets tested.
python3 -m pytest -q tests "$@"
