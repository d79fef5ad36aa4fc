#!/usr/bin/env bash
# palm's whole test suite from a fresh clone: installs the Debian packages, configures, builds and
# runs every ctest test. Extra arguments go to ctest (e.g. -L unit, -L interop, -R Fields).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash deploy/install-deps.sh
cmake --preset default
cmake --build --preset default
ctest --preset default "$@"
