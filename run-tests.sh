#!/usr/bin/env bash
# Sets up everything on a fresh Debian 12 machine, builds the release preset and
# runs the default test suite. Exits non-zero on any failure.
#   ./run-tests.sh [extra ctest arguments, e.g. -L validation]
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh release
ctest --preset release "$@"
