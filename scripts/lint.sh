#!/usr/bin/env bash
# clang-format (must leave every file unchanged) and clang-tidy (.clang-tidy, warnings are
# errors) on the project's C++ files that changed:
#   scripts/lint.sh            files changed by the recent work: since the last commit made
#                              more than 6 hours before HEAD (a session's submission), or all
#                              files when the whole history is younger
#   scripts/lint.sh REF        files changed since REF
#   scripts/lint.sh --all      every file
# Needs build/compile_commands.json (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
base=""
if [ $# -gt 0 ] && [ "$1" != "--all" ]; then
  base=$1
elif [ $# -eq 0 ]; then
  head_date=$(git log -1 --format=%cI HEAD)
  base=$(git rev-list -1 --before="$(date -d "$head_date - 6 hours" --iso-8601=seconds)" HEAD || true)
fi
if [ -n "$base" ]; then
  echo "lint: files changed since $(git log -1 --format='%h %cI' "$base")"
  mapfile -t files < <(git diff --name-only --diff-filter=d "$base" -- '*.cpp' '*.h')
else
  mapfile -t files < <(git ls-files '*.cpp' '*.h')
fi
[ ${#files[@]} -eq 0 ] && { echo "lint: no C++ files to check"; exit 0; }
clang-format --dry-run -Werror "${files[@]}"
echo "lint: clang-format clean on ${#files[@]} files"
[ -f build/compile_commands.json ] || bash scripts/build.sh --tests --bench
sources=()
for f in "${files[@]}"; do
  case "$f" in tests/fuzz/*) continue ;; esac  # clang-only targets, not in the gcc database
  [[ "$f" == *.cpp ]] && sources+=("$f")
done
[ ${#sources[@]} -eq 0 ] && { echo "lint: no C++ sources for clang-tidy"; exit 0; }
log=$(mktemp)
set +e
# A source whose preprocessed input passed before is not checked again (the cache and its key:
# scripts/clang_tidy_cached.py).
python3 scripts/clang_tidy_cached.py build "${sources[@]}" >"$log" 2>&1
rc=$?
set -e
grep -v -E '^[0-9]+ warnings? (and [0-9]+ errors? )?generated|^Suppressed [0-9]+ warnings|^Use -header-filter' "$log" || true
rm -f "$log"
[ $rc -eq 0 ] || { echo "lint: clang-tidy found problems"; exit 1; }
echo "lint: clang-tidy clean on ${#sources[@]} sources"
