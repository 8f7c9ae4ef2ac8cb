#!/usr/bin/env bash
# The README's "test" command (what CI runs): sets up if needed and builds, checks the formatting,
# runs the whole ctest suite, then builds everything again with warnings as errors (build-werror/,
# the `werror` preset). The format check comes first of the checks: it takes seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/setup.sh
packaging/check_format.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900
cmake --preset werror >/dev/null
cmake --build --preset werror --parallel "$(nproc)"
