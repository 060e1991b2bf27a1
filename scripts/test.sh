#!/usr/bin/env bash
# Fresh machine to test report: installs what devo needs, then runs every gate:
#   1. clang-format and clang-tidy on the C++ sources           (scripts/lint.sh)
#   2. libFuzzer targets, 30 s each, zero crashes               (scripts/fuzz.sh 30)
#   3. the test suite under ASan + UBSan + LeakSanitizer        (scripts/sanitize.sh)
#   4. the test suite in the Release build (tests + benchmarks built)
# Set DEVO_QUICK=1 to run only step 4.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR=$PWD
# Each step's wall time is printed when it ends, so a slow CI run shows where the time went.
step() {
  local name=$1 start=$SECONDS
  shift
  echo "== $name"
  "$@"
  echo "== $name: $((SECONDS - start)) s"
}
step setup bash scripts/setup.sh
step build bash scripts/build.sh --tests --bench
if [ "${DEVO_QUICK:-0}" != 1 ]; then
  step lint bash scripts/lint.sh
  step fuzz bash scripts/fuzz.sh "${DEVO_FUZZ_SECONDS:-30}"
  step sanitize bash scripts/sanitize.sh
fi
step "tests (Release)" ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600
echo "== total: $SECONDS s"
