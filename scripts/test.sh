#!/usr/bin/env bash
# Installs what is missing, configures, builds everything and runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/setup-deps.sh --tests
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
cd build
ctest --output-on-failure -j "$jobs" --timeout 600
