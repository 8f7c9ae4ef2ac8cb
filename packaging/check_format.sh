#!/usr/bin/env bash
# Fails, listing the files, when a tracked C++ file in core, gui, cuda or tests differs from what
# clang-format makes of it with the repository's .clang-format. Fix with:
#   git ls-files -- core gui cuda tests | grep -E '\.(cpp|hpp|h|cu|cuh)$' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files -- core gui cuda tests | grep -E '\.(cpp|hpp|h|cu|cuh)$')
clang-format --dry-run --Werror "${files[@]}"
echo "format: ${#files[@]} files match .clang-format" >&2
