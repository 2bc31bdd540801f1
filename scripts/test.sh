#!/usr/bin/env bash
# Installs what is missing, builds (tests included) and runs the whole test suite through CTest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
build_dir="${CANOPY_BUILD_DIR:-$here/build/release}"
ctest --test-dir "$build_dir" --output-on-failure -j "${CANOPY_JOBS:-$(nproc)}" "$@"
