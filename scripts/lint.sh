#!/usr/bin/env bash
# clang-format (must leave every file unchanged) and clang-tidy (.clang-tidy, warnings are
# errors) on the project's C++ files: those changed since REF when given (scripts/lint.sh
# origin/main), otherwise all of them. Needs build/compile_commands.json (scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then
  mapfile -t files < <(git diff --name-only --diff-filter=d "$1" -- '*.cpp' '*.h')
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
log=$(mktemp)
set +e
printf '%s\n' "${sources[@]}" | xargs -P "$(nproc)" -n 4 clang-tidy -p build --quiet >"$log" 2>&1
rc=$?
set -e
grep -v -E '^[0-9]+ warnings? (and [0-9]+ errors? )?generated|^Suppressed [0-9]+ warnings|^Use -header-filter' "$log" || true
rm -f "$log"
[ $rc -eq 0 ] || { echo "lint: clang-tidy found problems"; exit 1; }
echo "lint: clang-tidy clean on ${#sources[@]} sources"
