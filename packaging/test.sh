#!/usr/bin/env bash
# The README's "test" command: sets up if needed, builds, and runs the whole ctest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/setup.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900
