#!/usr/bin/env bash
# What CI (scripts/test.sh) leaves out to stay inside 45 minutes on 2 cores, for a machine with
# time to spare (a nightly job, or before a release):
#   1. the whole suite under ASan + UBSan + LeakSanitizer, the long LibTorch tests included
#   2. every libFuzzer target for DEVO_FUZZ_SECONDS (default 600 s) each
#   3. the odometry table (bench/run_odometry_table.sh: every synthetic row, the KITTI excerpt
#      where ../shared/data has it, the classical KLT peer)
# About 2.5 hours on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR=$PWD
bash scripts/setup.sh
bash scripts/build.sh --tests --bench
echo "== sanitize (all tests)"; DEVO_SANITIZE_ALL=1 bash scripts/sanitize.sh
echo "== fuzz";                 bash scripts/fuzz.sh "${DEVO_FUZZ_SECONDS:-600}"
echo "== odometry table";       bash bench/run_odometry_table.sh
