#!/bin/sh
# check-m4-objects.sh - size report and embedded-safety checks for the
# Cortex-M4F objects of the Axcam runtime core.
#
# usage: check-m4-objects.sh [-m LIBM_A] [-k "SYMBOLS"] [-b TEXT_BUDGET] [-B] OBJECT...
#   -m LIBM_A       newlib's libm.a for this multilib: any of its functions
#                   referenced by the objects (other than sqrtf, fabsf, and
#                   sinf, cosf for the views of the map builder) fails
#   -k "SYMBOLS"    device footprint: the .text a firmware using only these
#                   functions links (ld -r --gc-sections -u SYMBOL...)
#   -K "SYMBOLS"    another footprint, reported only (no budget); may be given
#                   more than once; LABEL=SYM,SYM,... names the part in the summary
#   -b TEXT_BUDGET  .text bytes allowed for the footprint (or, without -k,
#                   for all objects together)
#   -B              make going over TEXT_BUDGET a failure (default: warning)
# environment: NM, SIZE, LD (default arm-none-eabi-nm, -size, -ld)
#
# Fails (exit 1) when an object
#   - references a soft-float double helper (__aeabi_dadd, __aeabi_f2d,
#     __aeabi_dcmp*, __adddf3, __extendsfdf2, ...): double arithmetic that
#     the single-precision FPU cannot do,
#   - references a libm function other than sqrtf/fabsf/sinf/cosf (the first two should
#     be inlined as vsqrt.f32/vabs.f32 with -fno-math-errno anyway),
#   - references malloc/free/calloc/realloc (or their _r/sbrk relatives),
#   - has a non-empty .data section (initialised writable data).
# Non-empty .bss is reported as a warning (the core should keep no state).
set -u
LC_ALL=C
export LC_ALL

NM=${NM:-arm-none-eabi-nm}
SIZE=${SIZE:-arm-none-eabi-size}
LD=${LD:-arm-none-eabi-ld}
LIBM=
KEEP=
KEEP_INFO=
BUDGET=
ENFORCE=0

while getopts m:k:K:b:B opt; do
    case $opt in
        m) LIBM=$OPTARG ;;
        k) KEEP=$OPTARG ;;
        K) KEEP_INFO="$KEEP_INFO${KEEP_INFO:+|}$OPTARG" ;;
        b) BUDGET=$OPTARG ;;
        B) ENFORCE=1 ;;
        *) echo "usage: $0 [-m libm.a] [-k symbols] [-K symbols] [-b text_budget] [-B] object..." >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))

if [ $# -eq 0 ]; then
    echo "check-m4-objects: no objects given" >&2
    exit 2
fi
for o in "$@"; do
    if [ ! -f "$o" ]; then
        echo "check-m4-objects: missing object $o" >&2
        exit 2
    fi
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/check-m4.XXXXXX") || exit 2
trap 'rm -rf "$tmp"' EXIT
trap 'exit 130' INT TERM

status=0
fail() {
    echo "FAIL: $*"
    status=1
}

# ---- size report ------------------------------------------------------------
echo "== Cortex-M4F core objects ($SIZE, Berkeley: text includes .rodata)"
"$SIZE" -t "$@" || exit 2

echo
echo "== per section (bytes)"
printf '%8s %8s %8s %8s  %s\n' .text .rodata .data .bss object
: > "$tmp/sections"
for o in "$@"; do
    "$SIZE" -A "$o" | awk -v obj="$o" '
        $1 ~ /^\.text/   { t += $2 }
        $1 ~ /^\.rodata/ { r += $2 }
        $1 ~ /^\.data/   { d += $2; if ($2 > 0) dn = dn " " $1 "(" $2 ")" }
        $1 ~ /^\.bss/ || $1 == "COMMON" { b += $2; if ($2 > 0) bn = bn " " $1 "(" $2 ")" }
        END { printf "%d|%d|%d|%d|%s|%s|%s\n", t, r, d, b, obj, dn, bn }' >> "$tmp/sections"
done
awk -F'|' '{ printf "%8d %8d %8d %8d  %s\n", $1, $2, $3, $4, $5 }' "$tmp/sections"
awk -F'|' '{ t += $1; r += $2; d += $3; b += $4 }
    END { printf "%8d %8d %8d %8d  (total)\n", t, r, d, b;
          printf "%d %d %d %d\n", t, r, d, b > "'"$tmp/total"'" }' "$tmp/sections"
read -r tot_text tot_ro tot_data tot_bss < "$tmp/total"
echo "total: .text=$tot_text .rodata=$tot_ro (flash $((tot_text + tot_ro))) .data=$tot_data .bss=$tot_bss"

# footprint "SYMBOLS" OBJECT...: what a firmware using only SYMBOLS links;
# prints the sections and leaves the .text bytes in $tmp/fptext.
footprint() {
    keep=$1
    shift
    echo
    echo "== device footprint: $keep (ld -r --gc-sections)"
    uflags=
    for sym in $keep; do uflags="$uflags -u $sym"; done
    # shellcheck disable=SC2086
    "$LD" -r --gc-sections $uflags -o "$tmp/footprint.o" "$@" || return 1
    for sym in $keep; do
        "$NM" -g --defined-only "$tmp/footprint.o" | awk '{ print $3 }' | grep -qx "$sym" ||
            echo "WARNING: $sym is not defined by the core objects"
    done
    "$SIZE" -A "$tmp/footprint.o" | awk '
        $1 ~ /^\.text/   { t += $2; if ($2 > 0) printf "  %-36s %6d\n", $1, $2 }
        $1 ~ /^\.rodata/ { r += $2; if ($2 > 0) printf "  %-36s %6d\n", $1, $2 }
        $1 ~ /^\.data/   { d += $2 }
        $1 ~ /^\.bss/    { b += $2 }
        END { printf "footprint: .text=%d .rodata=%d (flash %d) .data=%d .bss=%d\n", t, r, t + r, d, b;
              print t > "'"$tmp/fptext"'" }'
}

budget_what="all core objects"
budget_text=$tot_text
if [ -n "$KEEP_INFO" ]; then
    parts=
    old_ifs=$IFS
    IFS='|'
    for group in $KEEP_INFO; do
        IFS=$old_ifs
        case $group in
            *=*) label=$(echo "${group%%=*}" | tr '_' ' '); syms=$(echo "${group#*=}" | tr ',' ' ') ;;
            *) label=$group; syms=$group ;;
        esac
        if footprint "$syms" "$@"; then
            read -r part_text < "$tmp/fptext"
            parts="$parts$(printf '  %-40s %6d' "$label" "$part_text")
"
        else
            echo "WARNING: could not link the footprint of $syms"
        fi
        IFS='|'
    done
    IFS=$old_ifs
    echo
    echo "== flash (.text) a firmware links for each part (ld --gc-sections)"
    printf '%s' "$parts"
fi
if [ -n "$KEEP" ]; then
    if footprint "$KEEP" "$@"; then
        read -r budget_text < "$tmp/fptext"
        budget_what="the device footprint ($KEEP)"
    else
        echo "WARNING: could not link the footprint; budget applies to all objects"
    fi
fi

if [ -n "$BUDGET" ]; then
    if [ "$budget_text" -gt "$BUDGET" ]; then
        if [ "$ENFORCE" -eq 1 ]; then
            fail ".text of $budget_what is $budget_text bytes, over the budget of $BUDGET bytes"
        else
            echo "WARNING: .text of $budget_what is $budget_text bytes, over the budget of $BUDGET bytes"
        fi
    else
        echo "ok: .text of $budget_what is $budget_text bytes, within the budget of $BUDGET bytes"
    fi
fi

# ---- .data / .bss -----------------------------------------------------------
while IFS='|' read -r _t _r _d _b obj dnames bnames; do
    if [ -n "$dnames" ]; then
        fail "$obj has initialised data:$dnames"
    fi
    if [ -n "$bnames" ]; then
        echo "WARNING: $obj has zero-initialised state:$bnames"
    fi
done < "$tmp/sections"

# ---- undefined symbols ------------------------------------------------------
: > "$tmp/defined"
for o in "$@"; do
    "$NM" -g --defined-only "$o" | awk 'NF >= 3 { print $3 }' >> "$tmp/defined"
done
sort -u "$tmp/defined" -o "$tmp/defined"

if [ -n "$LIBM" ] && [ -f "$LIBM" ]; then
    "$NM" -g --defined-only "$LIBM" 2>/dev/null |
        awk 'NF >= 3 && $2 ~ /^[TW]$/ { print $3 }' | sort -u > "$tmp/libm"
else
    [ -n "$LIBM" ] && echo "WARNING: $LIBM not found; using a built-in list of libm names"
    : > "$tmp/libm"
fi
# Names checked even without libm.a (double and float forms).
for f in sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh \
         exp exp2 expm1 log log2 log10 log1p pow sqrt cbrt hypot fabs \
         floor ceil round lround llround trunc rint lrint nearbyint fmod \
         remainder modf frexp ldexp scalbn fmin fmax fma copysign nan erf erfc \
         tgamma lgamma sincos; do
    echo "$f"; echo "${f}f"; echo "${f}l"
done >> "$tmp/libm"
sort -u "$tmp/libm" -o "$tmp/libm"

echo
echo "== undefined symbols"
for o in "$@"; do
    "$NM" -u "$o" | awk '{ print $NF }' | sort -u > "$tmp/undef"
    ext=$(comm -23 "$tmp/undef" "$tmp/defined" | tr '\n' ' ')
    echo "$o: ${ext:-(no external references)}"

    dbl=$(grep -E '^(__aeabi_(d[a-z0-9]*|[a-z0-9]*2d|c[a-z]*dcmp[a-z0-9]*|cdrcmp[a-z0-9]*)|__[a-z]*df[a-z]*[0-9]*)$' "$tmp/undef" | tr '\n' ' ')
    [ -n "$dbl" ] && fail "$o calls soft-float double helpers: $dbl"

    heap=$(grep -E '^(malloc|free|calloc|realloc|reallocarray|aligned_alloc|memalign|posix_memalign|valloc|pvalloc|_malloc_r|_free_r|_calloc_r|_realloc_r|sbrk|_sbrk|_sbrk_r)$' "$tmp/undef" | tr '\n' ' ')
    [ -n "$heap" ] && fail "$o uses the heap: $heap"

    lm=$(comm -12 "$tmp/undef" "$tmp/libm" | grep -v -E '^(sqrtf|fabsf|sinf|cosf)$' | tr '\n' ' ')
    [ -n "$lm" ] && fail "$o calls libm functions (only sqrtf, fabsf, sinf, cosf allowed): $lm"

    inl=$(grep -E '^(sqrtf|fabsf)$' "$tmp/undef" | tr '\n' ' ')
    [ -n "$inl" ] && echo "note: $o calls $inl out of line (expected inline vsqrt/vabs with -fno-math-errno)"
done

echo
if [ "$status" -eq 0 ]; then
    echo "check-m4-objects: OK (no soft double, no libm beyond sqrtf, fabsf, sinf, cosf, no heap, no .data)"
else
    echo "check-m4-objects: FAILED"
fi
exit "$status"
