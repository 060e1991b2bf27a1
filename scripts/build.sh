#!/usr/bin/env bash
# Configures and builds devo (Release) into build/, with the tests and benchmarks when asked:
#   scripts/build.sh [--tests] [--bench] [extra cmake arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR=$PWD  # lets clones in other folders share the cache
tests=OFF bench=OFF extra=()
for a in "$@"; do
  case "$a" in
    --tests) tests=ON ;;
    --bench) bench=ON ;;
    *) extra+=("$a") ;;
  esac
done
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
[ -f build/CMakeCache.txt ] && generator=()  # keep the generator the folder was made with
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DDEVO_BUILD_TESTS="$tests" -DDEVO_BUILD_BENCHMARKS="$bench" "${extra[@]}" >/dev/null
cmake --build build --parallel "$(nproc)"
