#!/usr/bin/env bash
# Fuzz the generated C with libFuzzer + AddressSanitizer + UndefinedBehaviorSanitizer.
#
#   bash tests/fuzz/run_fuzz.sh [SECONDS]     # SECONDS per target, default 600 (make fuzz)
#
# 1. builds tests/fuzz/fuzz_axis.c and tests/fuzz/fuzz_flight.c against generated/src/*.c with
#    clang -fsanitize=fuzzer,address,undefined (every sanitizer report aborts);
# 2. replays every file in tests/fuzz/regressions/ (axis-* through fuzz_axis, flight-*
#    through fuzz_flight, anything else through both): each must run clean;
# 3. fuzzes each target for SECONDS, starting from tests/fuzz/corpus/<target>/ plus the
#    corpus kept in $FUZZ_OUT from earlier runs. By default a crash does not stop the run
#    (-fork=$FUZZ_JOBS -ignore_crashes=1) so one known bug cannot hide the others; every
#    crashing input is written to $FUZZ_OUT/artifacts/<target>/;
# 4. prints per target: executions, edge coverage and features (libFuzzer's cov/ft over the
#    final corpus), corpus size, crash count and the distinct crash signatures; with
#    FUZZ_COVERAGE=1 (default) also llvm-cov line/region coverage of generated/src/*.c.
#
# Exit status: 0 when every regression replays clean and no crash was found, 1 otherwise,
# 2 when the toolchain lacks libFuzzer.
#
# Environment: CC (clang), FUZZ_OUT (build/fuzz), FUZZ_TARGETS ("axis flight"),
# FUZZ_JOBS (1 fork worker), FUZZ_SEED (unset: random), FUZZ_STOP_ON_CRASH (0; 1 = classic
# libFuzzer, stop at the first crash), FUZZ_CFLAGS (extra flags, e.g. -DQMPC_FUZZ_MAX_ABS=1e6
# for the realistic-magnitude profile), FUZZ_COVERAGE (1), LLVM_PROFDATA / LLVM_COV.
set -u

SECONDS_PER_TARGET=${1:-600}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT" || exit 1
CC=${CC:-clang}
OUT=${FUZZ_OUT:-$ROOT/build/fuzz}
TARGETS=${FUZZ_TARGETS:-axis flight}
JOBS=${FUZZ_JOBS:-1}
STOP=${FUZZ_STOP_ON_CRASH:-0}
COVERAGE=${FUZZ_COVERAGE:-1}
EXTRA=${FUZZ_CFLAGS:-}
SAN="-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
SRC="$OUT/src"   # snapshot of generated/ (it may be regenerated while a long run goes on)
CFLAGS="-g -O1 -std=c99 -Wall -Wextra -I$SRC/generated/include -I$SRC/generated/src"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

case "$SECONDS_PER_TARGET" in
    ''|*[!0-9]*) echo "run_fuzz.sh: SECONDS must be a non-negative integer, got '$SECONDS_PER_TARGET'" >&2; exit 2 ;;
esac

max_len() { if [ "$1" = flight ]; then echo 2048; else echo 512; fi; }

mkdir -p "$OUT/bin"
probe="$OUT/bin/probe_libfuzzer"
printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' \
    > "$probe.c"
if ! "$CC" -fsanitize=fuzzer,address,undefined "$probe.c" -o "$probe" >"$probe.log" 2>&1; then
    echo "run_fuzz.sh: $CC cannot build with -fsanitize=fuzzer,address,undefined (no libFuzzer):" >&2
    cat "$probe.log" >&2
    echo "install clang with libFuzzer (Debian: apt-get install clang) or set CC" >&2
    exit 2
fi

# ---------------------------------------------------------------- build
rm -rf "$SRC"
mkdir -p "$SRC/generated"
cp -r generated/include generated/src "$SRC/generated/" || { echo "run_fuzz.sh: cannot copy generated/" >&2; exit 1; }
cp tests/fuzz/fuzz_*.c "$SRC/"
echo "== sources: generated/ snapshot in $SRC ($(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo no-git)$(git -C "$ROOT" status --porcelain generated 2>/dev/null | grep -q . && echo ', generated/ modified'))"
for t in $TARGETS; do
    echo "== build fuzz_$t"
    # shellcheck disable=SC2086
    if ! "$CC" $CFLAGS $SAN $EXTRA "$SRC"/generated/src/*.c "$SRC/fuzz_$t.c" -lm -o "$OUT/bin/fuzz_$t"; then
        echo "run_fuzz.sh: build of fuzz_$t failed" >&2
        exit 1
    fi
done

# first line of a replay that says what went wrong
signature() {
    "$1" "$2" 2>&1 | grep -m1 -E "runtime error|property violated|ERROR: AddressSanitizer|ERROR: LeakSanitizer|ERROR: libFuzzer|SUMMARY" \
        | sed -E 's/0x[0-9a-f]+/0x/g; s/==[0-9]+==/==/g'
}

# ---------------------------------------------------------------- regressions
status=0
nreg=0
nregfail=0
shopt -s nullglob
for f in tests/fuzz/regressions/*; do
    [ -f "$f" ] || continue
    base=$(basename "$f")
    case "$base" in
        axis-*) bins="axis" ;;
        flight-*) bins="flight" ;;
        *) bins="$TARGETS" ;;
    esac
    for t in $bins; do
        case " $TARGETS " in *" $t "*) ;; *) continue ;; esac
        nreg=$((nreg + 1))
        if "$OUT/bin/fuzz_$t" -runs=1 "$f" >"$OUT/replay.log" 2>&1; then
            echo "regression ok    fuzz_$t $base"
        else
            nregfail=$((nregfail + 1))
            status=1
            echo "REGRESSION FAIL  fuzz_$t $base: $(signature "$OUT/bin/fuzz_$t" "$f")"
        fi
    done
done
echo "== regressions: $nreg replays, $nregfail failing"

# ---------------------------------------------------------------- fuzz
if [ "$SECONDS_PER_TARGET" -gt 0 ]; then
    for t in $TARGETS; do
        corpus="$OUT/corpus/$t"
        art="$OUT/artifacts/$t"
        mkdir -p "$corpus" "$art"
        [ -d "tests/fuzz/corpus/$t" ] && cp -n tests/fuzz/corpus/"$t"/* "$corpus"/ 2>/dev/null
        before=$(find "$art" -type f | wc -l)
        opts=(-max_total_time="$SECONDS_PER_TARGET" -max_len="$(max_len "$t")" -len_control=0
              -print_final_stats=1 -artifact_prefix="$art/" -timeout=10 -rss_limit_mb=2048)
        [ -n "${FUZZ_SEED:-}" ] && opts+=(-seed="$FUZZ_SEED")
        [ "$STOP" = 1 ] || opts+=(-fork="$JOBS" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
        echo "== fuzz_$t for ${SECONDS_PER_TARGET}s: ${opts[*]}"
        "$OUT/bin/fuzz_$t" "${opts[@]}" "$corpus" >"$OUT/fuzz_$t.log" 2>&1
        rc=$?
        execs=$(grep -oE '^#[0-9]+' "$OUT/fuzz_$t.log" | tail -1 | tr -d '#')
        # edge coverage and features of the final corpus, the same measure in both modes
        inited=$("$OUT/bin/fuzz_$t" -runs=0 -max_len="$(max_len "$t")" "$corpus" 2>&1 | grep -m1 -E 'INITED|DONE')
        cov=$(echo "$inited" | grep -oE 'cov: [0-9]+' | grep -oE '[0-9]+')
        ft=$(echo "$inited" | grep -oE 'ft: [0-9]+' | grep -oE '[0-9]+')
        ncorp=$(find "$corpus" -type f | wc -l)
        after=$(find "$art" -type f | wc -l)
        crashes=$((after - before))
        echo "fuzz_$t: executions ${execs:-0}, cov ${cov:-?} edges, ft ${ft:-?} features," \
             "corpus $ncorp files, new crashes $crashes (libFuzzer exit $rc, log $OUT/fuzz_$t.log)"
        if [ "$crashes" -gt 0 ] || { [ "$rc" -ne 0 ] && [ "$STOP" = 1 ]; }; then
            status=1
        fi
        if [ "$after" -gt 0 ]; then
            echo "   distinct crash signatures in $art (keep one input of each in tests/fuzz/regressions/$t-NAME):"
            for a in "$art"/*; do
                echo "$(signature "$OUT/bin/fuzz_$t" "$a" | sed -E 's/at step [0-9]+/at step N/')|$(basename "$a")"
            done | sort -t'|' -k1,1 | awk -F'|' '{n[$1]++; if (!($1 in f)) f[$1]=$2} END {for (k in n) printf "     %5d x %s  (e.g. %s)\n", n[k], k, f[k]}' | sort -rn
        fi
    done
fi

# ---------------------------------------------------------------- source coverage
if [ "$COVERAGE" = 1 ] && [ "$SECONDS_PER_TARGET" -gt 0 ]; then
    PROFDATA=${LLVM_PROFDATA:-$(command -v llvm-profdata || true)}
    LCOV=${LLVM_COV:-$(command -v llvm-cov || true)}
    if [ -n "$PROFDATA" ] && [ -n "$LCOV" ]; then
        profiles=()
        objs=()
        for t in $TARGETS; do
            bin="$OUT/bin/cov_$t"
            # shellcheck disable=SC2086
            "$CC" $CFLAGS $EXTRA -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping \
                "$SRC"/generated/src/*.c "$SRC/fuzz_$t.c" -lm -o "$bin" || continue
            LLVM_PROFILE_FILE="$OUT/cov_$t.profraw" "$bin" -runs=0 -max_len="$(max_len "$t")" \
                "$OUT/corpus/$t" >/dev/null 2>&1
            profiles+=("$OUT/cov_$t.profraw")
            objs+=(-object "$bin")
        done
        if [ "${#profiles[@]}" -gt 0 ]; then
            "$PROFDATA" merge -sparse "${profiles[@]}" -o "$OUT/cov.profdata"
            echo "== source coverage of generated/ by the final corpora (llvm-cov report)"
            "$LCOV" report "${objs[@]:1}" -instr-profile="$OUT/cov.profdata" "$SRC"/generated/src/*.c \
                | sed 's/^/   /'
        fi
    else
        echo "== (llvm-profdata / llvm-cov not found: no source coverage report)"
    fi
fi

if [ "$status" -eq 0 ]; then
    echo "== run_fuzz.sh: clean"
else
    echo "== run_fuzz.sh: FAILURES (see above)"
fi
exit "$status"
