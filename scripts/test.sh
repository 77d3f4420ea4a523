#!/usr/bin/env bash
# Runs every test: installs what the tests need, builds once (the release profile is shared by
# `cargo test --release` and the wheel), then the Rust tests and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-system-deps.sh
python3 -m pip install -q --disable-pip-version-check ".[test]"
cargo test --workspace --release -- --test-threads=1
# Run pytest from outside the source tree so the installed package is what gets tested.
python3 -m pytest -q tests "$@"
