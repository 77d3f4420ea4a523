#!/usr/bin/env bash
# Runs every test on a fresh machine, in a clone with nothing beside it:
#  1. the Debian packages the tests need (scripts/install-system-deps.sh);
#  2. the wheel, built once with the release profile (`cargo test --release` shares it);
#  3. the Rust tests;
#  4. the wheel installed into a fresh virtual environment whose PATH holds no cargo or rustc,
#     and there: pytest, the docstrings' examples (doctests) and the native module's stubs
#     (mypy.stubtest), all against the installed package.
# Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bash scripts/install-system-deps.sh
python3 -m pip install -q --disable-pip-version-check "maturin>=1.7,<2"

echo "== wheel (maturin build --release)"
rm -rf dist
python3 -m maturin build --release --out dist
wheel=$(ls dist/misc3d-*.whl)
echo "wheel: $wheel ($(du -k "$wheel" | cut -f1) KiB)"

echo "== Rust tests (cargo test --release)"
cargo test --workspace --release -- --test-threads=1

echo "== the wheel in a fresh virtual environment, no Rust toolchain on PATH"
venv="$root/.venv-test"
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check "${wheel}[test]"
# PATH without the directories that hold cargo or rustc
clean_path="$venv/bin"
IFS=: read -r -a dirs <<<"$PATH"
for d in "${dirs[@]}"; do
    [ -z "$d" ] || [ -e "$d/cargo" ] || [ -e "$d/rustc" ] || clean_path="$clean_path:$d"
done
run() { env PATH="$clean_path" CARGO_HOME=/nonexistent RUSTUP_HOME=/nonexistent "$@"; }
if run sh -c 'command -v cargo || command -v rustc' >/dev/null; then
    echo "a Rust toolchain is still on the test PATH" >&2
    exit 1
fi
run misc3d-view --version
run "$venv/bin/python" -m mypy.stubtest misc3d._misc3d
# The installed package's docstrings (examples that open a viewer run it headless).
run env MISC3D_VIEW=offscreen "$venv/bin/python" -m pytest -q -p no:cacheprovider \
    --doctest-modules --pyargs misc3d
# Run pytest from the repository root: the package is imported from the virtual environment
# (the sources live under python/, which is not on sys.path).
run "$venv/bin/python" -m pytest -q tests "$@"
