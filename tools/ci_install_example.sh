#!/usr/bin/env bash
# Installs gaitsynth into a temporary prefix and builds + runs examples/controller against the INSTALLED package
# (CMAKE_PREFIX_PATH = that prefix only, no package registry, so the build tree cannot be found by mistake).
# Usage: tools/ci_install_example.sh [BUILD_DIR] [PREFIX]
#   BUILD_DIR  an existing build of this tree: reused (an incremental build, then `cmake --install`); without it a
#              fresh install-only build (no tests, no benchmarks, no Python) is configured in a temporary folder
#   PREFIX     where to install (default: a new temporary folder, removed at the end unless KEEP=1)
# NO_BUILD=1 skips the incremental build of BUILD_DIR (when it is known to be up to date).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-}"
work="$(mktemp -d "${TMPDIR:-/tmp}/gaitsynth-install.XXXXXX")"
prefix="${2:-$work/prefix}"
cleanup() { if [ "${KEEP:-0}" != 1 ]; then rm -rf "$work"; else echo "ci_install_example: kept $work" >&2; fi; }
trap cleanup EXIT
start=$(date +%s)

# 1. the package: reuse the given build, or configure one that builds only what is installed
if [ -n "$build" ]; then
  [ -f "$build/CMakeCache.txt" ] || { echo "ci_install_example: $build is not a configured build dir" >&2; exit 2; }
  if [ "${NO_BUILD:-0}" != 1 ]; then cmake --build "$build" -j2; fi
else
  build="$work/build"
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DGAITSYNTH_BUILD_TESTS=OFF -DGAITSYNTH_BUILD_BENCH=OFF \
    -DGAITSYNTH_BUILD_PYTHON=OFF
  cmake --build "$build" -j2
fi
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
echo "ci_install_example: installed into $prefix ($(wc -l < "$work/install.log") files)"

# 2. the example, from a copy outside the source tree, against the installed package only
cp -r "$repo/examples/controller" "$work/controller-src"
cmake -S "$work/controller-src" -B "$work/controller-build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
found="$(sed -n 's/^gaitsynth_DIR:PATH=//p' "$work/controller-build/CMakeCache.txt")"
case "$found" in
  "$prefix"/*) echo "ci_install_example: example uses $found" ;;
  *) echo "ci_install_example: example found gaitsynth at '$found', not under $prefix" >&2; exit 1 ;;
esac
cmake --build "$work/controller-build" -j2

# 3. run it: it loads the installed config and model, walks, is pushed, must not fall
"$work/controller-build/gaitsynth_controller"
"$prefix/bin/gaitsynth" inspect "$prefix/share/gaitsynth/swing_kmp.pb" > /dev/null
# the installed Python module (when this build has it) finds the installed model
site="$(ls -d "$prefix"/lib/python3*/site-packages 2>/dev/null | head -n 1)"
if [ -n "$site" ] && ls "$site"/gaitsynth*.so > /dev/null 2>&1; then
  PYTHONPATH="$site" /usr/bin/python3 -c "
import gaitsynth as gs, os, sys
p = gs.default_model_path()
assert os.path.realpath(p).startswith(os.path.realpath(sys.argv[1])), p
print('ci_install_example: python module', gs.__version__, 'loads', p, gs.load_model(p))" "$prefix"
fi
echo "ci_install_example: passed in $(( $(date +%s) - start )) s"
