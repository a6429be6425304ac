#!/usr/bin/env bash
# Runs the libFuzzer targets of a POLAR_FUZZ build (docs/fuzzing.md), two at a time:
#   fuzz/run.sh BUILD_DIR WORK_DIR (--seconds N | --runs N) [TARGET...]
# Every folder fuzz/corpus/<target>/ names a target; without TARGETs all of them run (a
# corpus without a built target is a failure). Each run starts from the seeds and from
# what an earlier run in WORK_DIR found (WORK_DIR/<target>/corpus, where new inputs go;
# the tree's corpus is only read), with fuzz/dict/<target>.dict if there is one, leak
# detection on, and writes WORK_DIR/<target>/log and any crash/leak/timeout input as
# WORK_DIR/<target>/crash-* etc. Prints one line per target (executions, exec/s,
# coverage) and exits 1 if any target failed. POLAR_FUZZ_SEED=N fixes libFuzzer's random
# seed (the smoke run of scripts/test.sh does, so that CI replays the same mutations);
# unset, each run draws its own, which is what a long run wants.
set -uo pipefail
cd "$(dirname "$0")/.."
[[ $# -ge 4 ]] || { echo "usage: fuzz/run.sh BUILD_DIR WORK_DIR (--seconds N | --runs N) [TARGET...]" >&2; exit 2; }
build=$(realpath -m "$1") work=$(realpath -m "$2") mode=$3 amount=$4
shift 4
case $mode in
  --seconds) limit=(-max_total_time="$amount") ;;
  --runs) limit=(-runs="$amount") ;;
  *) echo "fuzz/run.sh: $mode: expected --seconds or --runs" >&2; exit 2 ;;
esac
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  for d in fuzz/corpus/*/; do targets+=("$(basename "$d")"); done
fi
parallel=${POLAR_FUZZ_JOBS:-2}

run_one() {
  local t=$1 bin="$build/fuzz/$1" dir="$work/$1"
  mkdir -p "$dir/corpus"
  if [[ ! -x $bin ]]; then
    echo "FAIL $t: $bin is not built (cmake --build $build --target polar_fuzz)" >"$dir/result"
    return 1
  fi
  local dict=() seed=()
  [[ -f fuzz/dict/$t.dict ]] && dict=(-dict="fuzz/dict/$t.dict")
  [[ -n ${POLAR_FUZZ_SEED:-} ]] && seed=(-seed="$POLAR_FUZZ_SEED")
  # -timeout: one input taking longer is a finding; -rss_limit_mb: so is more memory.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:allocator_may_return_null=1 \
    nice -n "${POLAR_FUZZ_NICE:-10}" "$bin" "${limit[@]}" -detect_leaks=1 -timeout=25 -rss_limit_mb=2560 \
    -print_final_stats=1 -artifact_prefix="$dir/" "${dict[@]}" "${seed[@]}" "$dir/corpus" "fuzz/corpus/$t" >"$dir/log" 2>&1
  local rc=$?
  local execs rate cov
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$dir/log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$dir/log" | tail -1)
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$dir/log" | tail -1)
  if [[ $rc -ne 0 ]]; then
    local inputs
    inputs=$(find "$dir" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | tr '\n' ' ')
    { echo "FAIL $t: exit $rc after ${execs:-?} executions; log $dir/log; input: ${inputs:-none saved}"
      grep -m1 -E 'ERROR: |SUMMARY: ' "$dir/log"; } >"$dir/result"
    return 1
  fi
  echo "ok   $t: ${execs:-?} executions, ${rate:-?} exec/s, ${cov:-cov ?}, 0 crashes, 0 leaks" >"$dir/result"
}
export -f run_one
export build work
export limit_str="${limit[*]}"

mkdir -p "$work"
printf '%s\n' "${targets[@]}" | xargs -P "$parallel" -I{} bash -c 'limit=($limit_str); run_one "$@"' _ {}
status=0
for t in "${targets[@]}"; do
  cat "$work/$t/result" 2>/dev/null || { echo "FAIL $t: no result"; status=1; }
  grep -q '^FAIL' "$work/$t/result" 2>/dev/null && status=1
done
exit $status
