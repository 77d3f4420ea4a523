#!/usr/bin/env bash
# Builds the documentation site with warnings as errors (nitpicky: a broken cross-reference
# fails), into docs/_build/html, with the Python given as $PYTHON (default: the test
# environment .venv-test that scripts/test.sh makes, else python3) where misc3d is installed.
# Then checks that the build does fail on a broken cross-reference.
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYTHON:-}
if [ -z "$py" ]; then
    if [ -x .venv-test/bin/python ]; then py=.venv-test/bin/python; else py=python3; fi
fi
"$py" -m pip install -q --disable-pip-version-check \
    "sphinx>=8" "numpydoc>=1.8" "myst-parser>=4" "pydata-sphinx-theme>=0.16"
rm -rf docs/_build docs/generated
MISC3D_VIEW=offscreen "$py" -m sphinx -W -n --keep-going -q -b html docs docs/_build/html
echo "docs: docs/_build/html/index.html"

# The same build with one broken reference must fail.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp -r docs "$tmp/docs"
rm -rf "$tmp/docs/_build"
printf '\n\nSee {func}`misc3d.no_such_function`.\n' >> "$tmp/docs/from-r.md"
if MISC3D_DOCS_GALLERY=0 "$py" -m sphinx -W -n --keep-going -q -b html "$tmp/docs" "$tmp/out" \
        >"$tmp/log" 2>&1; then
    echo "docs: a broken cross-reference did not fail the build" >&2
    exit 1
fi
grep -q "no_such_function" "$tmp/log" || { cat "$tmp/log" >&2; exit 1; }
echo "docs: a broken cross-reference fails the build (as it must)"
