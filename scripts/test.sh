#!/usr/bin/env bash
# Bootstrap, build and run the whole test suite, then the unit tests again under
# AddressSanitizer + UndefinedBehaviorSanitizer, then a short run of each fuzz target
# (clang + libFuzzer). Exit status is the suite's.
set -uo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)

scripts/bootstrap.sh || exit 1

echo "== build (build/)"
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >build-configure.log 2>&1 \
  || { cat build-configure.log; exit 1; }
cmake --build build -j"$jobs" || exit 1

echo "== tests"
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 900
status=$?

# clang where there is one (bootstrap.sh installs it for the fuzz step): it builds this tree
# in well under gcc's time (line tables only), and a second compiler's warnings are errors too.
echo "== unit tests under ASan+UBSan (build-asan/)"
asan_compiler=()
if command -v clang++ >/dev/null && command -v clang >/dev/null; then
  asan_compiler=(-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)
fi
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOLAR_SANITIZE=ON "${asan_compiler[@]}" \
      >build-asan-configure.log 2>&1 \
  || { cat build-asan-configure.log; exit 1; }
cmake --build build-asan -j"$jobs" --target polar_unit_tests || exit 1
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
ctest --test-dir build-asan --output-on-failure -j"$jobs" -L unit --timeout 1800
asan_status=$?

# Each libFuzzer target for a short while, two at a time, from its seed corpus (which also
# replays the inputs kept from earlier crashes); a crash, leak or timeout fails the script.
# docs/fuzzing.md has the long run.
echo "== fuzz smoke runs (build-fuzz/, clang + libFuzzer, ${POLAR_FUZZ_SECONDS:-30} s per target)"
if ! command -v clang++ >/dev/null || ! command -v clang >/dev/null; then
  echo "test.sh: clang/clang++ not found: the fuzz step needs Debian's clang and libclang-rt-14-dev" \
       "(scripts/bootstrap.sh installs them)" >&2
  fuzz_status=1
else
  cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOLAR_FUZZ=ON \
        -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >build-fuzz-configure.log 2>&1 \
    || { cat build-fuzz-configure.log; exit 1; }
  cmake --build build-fuzz -j"$jobs" --target polar_fuzz || exit 1
  rm -rf build-fuzz/smoke
  # A fixed seed: CI replays the same mutations on the same tree; new ground is the long run's.
  POLAR_FUZZ_NICE=0 POLAR_FUZZ_SEED=${POLAR_FUZZ_SEED:-1} \
    fuzz/run.sh build-fuzz build-fuzz/smoke --seconds "${POLAR_FUZZ_SECONDS:-30}"
  fuzz_status=$?
fi

rm -f build-configure.log build-asan-configure.log build-fuzz-configure.log
if [[ $status -ne 0 || $asan_status -ne 0 || $fuzz_status -ne 0 ]]; then
  echo "test.sh: FAILED (tests: $status, sanitizer tests: $asan_status, fuzz smoke runs: $fuzz_status)"
  exit 1
fi
echo "test.sh: all passed"
