#!/usr/bin/env bash
# Compiles every planner/ source file for aarch64 (a flight computer) with Debian's cross
# compiler: objects only, no linking and no aarch64 libraries. It shows that the onboard code
# builds without the x86 paths (common/portability.h) and without anything but its header-only
# dependencies.
#   scripts/cross_check_planner.sh     installs g++-aarch64-linux-gnu when missing, then compiles
#   CANOPY_JOBS=N                      parallel compiles (default: nproc)
#
# The compiler sees: the C++ and C headers of its own aarch64 target; planner/ and common/ (and
# nothing else of the repository, so a planner file that includes a simulator header fails); and
# the host's Eigen, Boost and nlopt.hpp / nlopt.h, through a temporary directory of symlinks that
# is the compiler's sysroot. The sysroot replaces the compiler's default /usr/include, so the
# host's glibc and other headers are never on the search path.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cxx=aarch64-linux-gnu-g++
readelf=aarch64-linux-gnu-readelf

if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "cross_check_planner: installing g++-aarch64-linux-gnu" >&2
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
    g++-aarch64-linux-gnu >&2
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
sysroot_include="$tmp/sysroot/usr/include"
mkdir -p "$sysroot_include" "$tmp/src" "$tmp/obj" "$tmp/log"
for dep in /usr/include/eigen3/Eigen /usr/include/boost /usr/include/nlopt.hpp \
  /usr/include/nlopt.h; do
  if [[ ! -e "$dep" ]]; then
    echo "cross_check_planner: $dep is missing (scripts/setup.sh installs it)" >&2
    exit 1
  fi
  ln -s "$dep" "$sysroot_include/$(basename "$dep")"
done
ln -s "$here/planner" "$tmp/src/planner"
ln -s "$here/common" "$tmp/src/common"

mapfile -t sources < <(cd "$here" && find planner -name '*.cc' | LC_ALL=C sort)
if ((${#sources[@]} == 0)); then
  echo "cross_check_planner: no planner sources found" >&2
  exit 1
fi

compile() {  # compile SOURCE: the object and its log under $tmp, named after the source
  local source="$1" name="${1//\//_}"
  # The library's warning flags (cmake/CanopyHelpers.cmake), GCC 12's -Wno-restrict included.
  local flags=(-std=c++20 -O2 -Wall -Wextra -Wpedantic -Wno-restrict -Werror
    "--sysroot=$tmp/sysroot" "-I$tmp/src")
  if "$cxx" "${flags[@]}" -c "$tmp/src/$source" -o "$tmp/obj/$name.o" >"$tmp/log/$name" 2>&1 &&
    "$readelf" -h "$tmp/obj/$name.o" | grep -q 'Machine:.*AArch64'; then
    echo "ok   $source"
  else
    echo "FAIL $source"
  fi
}
export -f compile
export cxx readelf tmp

start=$SECONDS
results="$(printf '%s\n' "${sources[@]}" |
  xargs -P "${CANOPY_JOBS:-$(nproc)}" -I{} bash -c 'compile "$1"' _ {})"
echo "$results" | LC_ALL=C sort -k2
failed="$(echo "$results" | awk '$1 == "FAIL" {print $2}')"
if [[ -n "$failed" ]]; then
  for source in $failed; do
    echo "--- $source" >&2
    cat "$tmp/log/${source//\//_}" >&2
  done
  echo "cross_check_planner: $(echo "$failed" | wc -l) of ${#sources[@]} planner files" \
    "failed to compile for aarch64" >&2
  exit 1
fi
echo "cross_check_planner: all ${#sources[@]} planner files compile for aarch64" \
  "($("$cxx" -dumpfullversion), $((SECONDS - start)) s)"
