#!/usr/bin/env bash
# Fresh machine to test report: installs what devo needs, builds it with the tests and the
# benchmarks (so they keep compiling), and runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh --tests --bench
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 600
