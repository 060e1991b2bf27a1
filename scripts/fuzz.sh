#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 30)
# on a working copy of its seed corpus (tests/fuzz/corpus/<target>). Prints executions and
# crashes per target; exits 1 when any target found a crash (the reproducer is kept under
# build-fuzz/artifacts/). A longer run: scripts/fuzz.sh 3600.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
export CCACHE_BASEDIR=$PWD
# Objects with debug info (-g): without this ccache hashes the folder, and a clean clone in
# another folder (CI) would compile everything again.
export CCACHE_NOHASHDIR=1
targets=(trajectory calib times split config)
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DDEVO_BUILD_FUZZERS=ON >/dev/null
cmake --build build-fuzz --parallel "$(nproc)" --target "${targets[@]/#/fuzz_}" >/dev/null
mkdir -p build-fuzz/artifacts
status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  mkdir -p "$work"
  cp -n tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  log=build-fuzz/fuzz_$t.log
  set +e
  build-fuzz/tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
    -artifact_prefix=build-fuzz/artifacts/"$t"- "$work" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -oE 'Done [0-9]+ runs' "$log" | grep -oE '[0-9]+' || echo "?")
  crashes=$(ls build-fuzz/artifacts/ 2>/dev/null | grep -c "^$t-" || true)
  echo "fuzz: $t: $runs executions in ${seconds}s, exit $rc, $crashes crash file(s)"
  if [ "$rc" -ne 0 ]; then status=1; tail -n 30 "$log"; fi
done
exit $status
