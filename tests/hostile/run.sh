#!/usr/bin/env bash
# tests/hostile/run.sh AXCAM_BINARY [CASES.tsv...] — the hostile-input suite
# (README.md beside this script).
#
# Generates every gen/AREA.sh into its own input folder $IN, then runs every case of
# every cases/*.tsv (or only the files given) with a fresh, empty $OUT, a
# time limit and a memory limit, and checks the exit code, the message
# (grep -E over stdout+stderr), the post-check and the absence of any
# sanitizer report. Cases in cases/*-known.tsv are known failures: run and
# reported, but they do not fail the suite (one that passes is reported too,
# to be moved to its area's file). Prints one line per failure and a
# summary; exits 1 if any case failed.
#
# Environment: HOSTILE_TIMEOUT (seconds a case, 20), HOSTILE_MEM_MB (memory
# limit a case, 2048), HOSTILE_JOBS (cases run at once, 2), HOSTILE_TIMES=N
# (list the N slowest cases),
# AXCAM_FAKE_RIG_LIB (the emulated camera rig to preload; default: beside
# the binary, as the build puts it).
set -u

usage() { echo "usage: $0 AXCAM_BINARY [CASES.tsv...]" >&2; exit 2; }
[ $# -ge 1 ] || usage
[ -x "$1" ] && [ -f "$1" ] || { echo "$0: $1: not an executable file" >&2; exit 2; }

here=$(cd "$(dirname "$0")" && pwd)
AXCAM=$(realpath "$1")
shift
case_files=("$@")
[ ${#case_files[@]} -gt 0 ] || case_files=("$here"/cases/*.tsv)

timeout_s=${HOSTILE_TIMEOUT:-20}
mem_mb=${HOSTILE_MEM_MB:-2048}
jobs=${HOSTILE_JOBS:-2}
: "${AXCAM_FAKE_RIG_LIB:=$(dirname "$AXCAM")/tests/emul/libaxcam_fake_rig.so}"
AXCAM_FAKE_RIG_LIB=$(realpath -m "$AXCAM_FAKE_RIG_LIB")  # the cases run in their own folder
export AXCAM AXCAM_FAKE_RIG_LIB

# Memory: ulimit -d (the writable memory a process maps; not -v, which would
# count reserved address space such as each thread's malloc arena). A
# sanitizer build maps terabytes of shadow memory: its own RSS limit bounds it
# instead. halt_on_error: the first report ends the run, and every report
# fails the case whatever its exit code. A malloc too large for memory returns
# NULL as in the plain build (allocator_may_return_null; a C++ new still
# reports "out-of-memory": a size check belongs before it).
if grep -qaE '__asan_init|__ubsan_handle' "$AXCAM"; then
    sanitized=1
else
    sanitized=0
fi
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}halt_on_error=1:detect_leaks=1:verify_asan_link_order=0:hard_rss_limit_mb=$mem_mb:allocator_may_return_null=1"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:+$UBSAN_OPTIONS:}halt_on_error=1:print_stacktrace=1"
sanitizer_report='runtime error: |AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|ThreadSanitizer'

tmp=$(mktemp -d -t axcam-hostile.XXXXXX) || exit 1
cleanup() { chmod -R u+rwX "$tmp" 2> /dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
trap 'exit 130' INT TERM
# Each area (gen/AREA.sh, cases/AREA.tsv and AREA-known.tsv) has its own
# input folder $tmp/in/AREA: the areas' names cannot collide.
mkdir -p "$tmp/in" "$tmp/out" "$tmp/result"
area_of() { local b; b=$(basename "$1"); b=${b%.sh}; b=${b%.tsv}; echo "${b%-known}"; }
start=$SECONDS

# ---- the inputs ----------------------------------------------------------------
generator_failures=0
for g in "$here"/gen/*.sh; do
    [ -e "$g" ] || continue
    IN=$tmp/in/$(area_of "$g")
    mkdir -p "$IN"
    if ! (export IN && cd "$IN" && set -e && source "$g") > "$tmp/gen.log" 2>&1; then
        echo "FAIL ${g#"$here"/}: the generator failed:"
        sed 's/^/    /' "$tmp/gen.log" | head -40
        generator_failures=$((generator_failures + 1))
    fi
done

# ---- one case ------------------------------------------------------------------
# run_case ID WHERE EXIT REGEX COMMAND POST: writes result/ID ("ok" or the
# reasons) and result/ID.log (the output).
run_case() {
    local id=$1 where=$2 want=$3 regex=$4 cmd=$5 post=$6 in=$tmp/in/$(area_of "${2%%:*}")
    local out=$tmp/out/$id log=$tmp/result/$id.log res=$tmp/result/$id
    mkdir -p "$out"
    local t0=$SECONDS rc
    (
        cd "$out" || exit 99
        [ "$sanitized" = 1 ] || ulimit -d $((mem_mb * 1024))
        OUT=$out IN=$in exec timeout -k 5 "$timeout_s" bash -c "$cmd"
    ) < /dev/null > "$log" 2>&1
    rc=$?
    local why=()
    if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
        why+=("timed out after ${timeout_s} s, or killed (exit $rc, expected $want)")
    elif [ "$rc" != "$want" ]; then
        why+=("expected exit $want, got $rc")
    fi
    grep -Eq -- "$regex" "$log" || why+=("output does not match /$regex/")
    grep -Eq -- "$sanitizer_report" "$log" && why+=("sanitizer report")
    if [ "$post" != "-" ] &&
        ! (cd "$out" && OUT=$out IN=$in LOG=$log timeout -k 5 "$timeout_s" bash -c "$post") < /dev/null > /dev/null 2>&1; then
        why+=("post-check failed: $post")
    fi
    echo "$((SECONDS - t0)) $where" > "$res.time"
    [ $((SECONDS - t0)) -le 10 ] || echo "$((SECONDS - t0))" > "$res.slow"
    if [ ${#why[@]} -eq 0 ]; then
        echo ok > "$res"
    else
        local msg=${why[0]} w
        for w in "${why[@]:1}"; do msg+="; $w"; done
        echo "$msg" > "$res"
    fi
    chmod -R u+rwX "$out" 2> /dev/null
    rm -rf "$out"
}

# ---- every case ----------------------------------------------------------------
ids=() wheres=() cmds=() malformed=0 n=0
for f in "${case_files[@]}"; do
    [ -f "$f" ] || { echo "FAIL $f: no such case file"; malformed=$((malformed + 1)); continue; }
    rel=${f#"$here"/}
    line_no=0
    while IFS= read -r line || [ -n "$line" ]; do
        line_no=$((line_no + 1))
        line=${line%$'\r'}
        case $line in '' | '#'*) continue ;; esac
        IFS=$'\t' read -r -a field <<< "$line"
        if [ ${#field[@]} -ne 4 ] || ! [[ ${field[0]} =~ ^[0-9]+$ ]]; then
            echo "FAIL $rel:$line_no: expected 4 TAB-separated fields (exit, regex, command, post-check), got: $line"
            malformed=$((malformed + 1))
            continue
        fi
        n=$((n + 1))
        ids+=("$n")
        wheres+=("$rel:$line_no")
        cmds+=("${field[2]}")
        while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
        run_case "$n" "$rel:$line_no" "${field[0]}" "${field[1]}" "${field[2]}" "${field[3]}" &
    done < "$f"
done
wait

# ---- the report ----------------------------------------------------------------
failed=0 known=0 fixed=0
for k in "${!ids[@]}"; do
    id=${ids[$k]} where=${wheres[$k]}
    result=$(cat "$tmp/result/$id" 2> /dev/null || echo "no result (the runner lost it)")
    [ ! -e "$tmp/result/$id.slow" ] || echo "note $where: slow, $(cat "$tmp/result/$id.slow") s (keep a case under 10 s)"
    is_known=0
    case ${where%%:*} in *-known.tsv) is_known=1 ;; esac
    if [ "$result" = ok ]; then
        if [ $is_known = 1 ]; then
            fixed=$((fixed + 1))
            echo "KNOWN FAILURE NOW PASSES $where: ${cmds[$k]}  (move it to the area's own file)"
        fi
        continue
    fi
    if [ $is_known = 1 ]; then
        known=$((known + 1))
        echo "known failure $where: $result"
        echo "    \$ ${cmds[$k]}"
    else
        failed=$((failed + 1))
        echo "FAIL $where: $result"
        echo "    \$ ${cmds[$k]}"
    fi
    sed "s|$tmp|\$TMP|g; s/^/    | /" "$tmp/result/$id.log" | head -$((is_known ? 8 : 20))
done

if [ -n "${HOSTILE_TIMES:-}" ]; then
    echo "slowest cases (s):"
    cat "$tmp"/result/*.time 2> /dev/null | sort -rn | head -"$HOSTILE_TIMES" | sed 's/^/    /'
fi
failed=$((failed + malformed + generator_failures))
echo "hostile inputs: $n cases, $failed failed, $known known failures, $fixed known failures now pass ($((SECONDS - start)) s)"
[ "$failed" -eq 0 ]
