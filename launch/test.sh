#!/usr/bin/env bash
# The whole test suite, from a fresh machine: setup (Debian packages, configure, build with
# -Werror), the benchmarks' build, every ctest test; then the message decoders' libFuzzer
# targets (ASan + UBSan), built with clang in build-fuzz/ and run for a few seconds each.
# With --sanitize, also the whole suite built with AddressSanitizer + UndefinedBehaviorSanitizer
# in build-asan/ (a second full build, too long for CI's time budget: run it before a release
# and after changes to parsers or memory handling).
#
# Usage: launch/test.sh [--sanitize] [--no-fuzz] [extra ctest arguments, e.g. -L unit]
# (the extra arguments apply to build/ and build-asan/, not to the fuzz stage)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
sanitize=0
fuzz=1
ctest_args=()
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    --no-sanitize) sanitize=0 ;;  # the default; kept for old scripts
    --no-fuzz) fuzz=0 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) ctest_args+=("$arg") ;;
  esac
done

jobs="$(nproc)"
say() { printf '[test] %s\n' "$*"; }

start=$(date +%s)
"$root/launch/setup.sh" -DKINEMA_WERROR=ON
say "building the benchmarks (they are not run here)"
cmake --build "$root/build" --target bench -j "$jobs"
say "running the suite in build/"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs" "${ctest_args[@]}"

if [ "$sanitize" -eq 1 ]; then
  "$root/launch/setup.sh" --build-dir "$root/build-asan" -DKINEMA_WERROR=ON \
    -DKINEMA_SANITIZE_ADDRESS=ON -DKINEMA_SANITIZE_UNDEFINED=ON
  say "running the suite under AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/"
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}" \
    UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}" \
    ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" "${ctest_args[@]}"
fi

if [ "$fuzz" -eq 1 ]; then
  fuzz_start=$(date +%s)
  # libFuzzer needs clang; this build holds msgs and the fuzz targets only, so it is quick.
  CC=clang-14 CXX=clang++-14 "$root/launch/setup.sh" --build-dir "$root/build-fuzz" \
    -DKINEMA_WERROR=ON -DKINEMA_BUILD_FUZZERS=ON
  say "fuzzing each message decoder from its seed corpus in build-fuzz/"
  ctest --test-dir "$root/build-fuzz" -L fuzz --output-on-failure -j "$jobs"
  say "fuzz stage passed in $(( $(date +%s) - fuzz_start )) s"
fi
say "all passed in $(( $(date +%s) - start )) s"
