#!/usr/bin/env bash
# The README's test command: set-up, build, the whole test suite with CTest (C++ and Python), then the installed
# package checked by building and running examples/controller against it.
# Usage: tools/run_tests.sh [BUILD_DIR]     (default: build)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$repo/build}"
cd "$repo"
bash tools/install_deps.sh
bash datasets/fetch_cmu.sh 08 35
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j2
ctest --test-dir "$build" --output-on-failure -j2 --timeout 600
# the installed package: cmake --install into a temporary prefix, examples/controller built against it and run
NO_BUILD=1 bash tools/ci_install_example.sh "$build"
