#!/usr/bin/env bash
# Fresh machine to result: installs what devo needs, builds it, and runs `devo demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/app/devo demo "$@"
