#!/bin/sh
# determinism.sh SRC_DIR EMBED_C GOLDEN WORK_DIR [WORLD_GOLDEN [GENERATED_DIR]]
# Compiles the generation library's sources and the golden driver with every
# available compiler at -O0, -O2 and -O3 (plus -O3 -march=native and one
# ASan+UBSan build) and checks that each prints exactly the golden digests
# (and, given WORLD_GOLDEN, the world tiles' digests: golden_driver 2 --world).
# Flags are the project's determinism flags: -ffp-contract=off, no fast-math.
# GENERATED_DIR holds the build's uc_constants.h (default: EMBED_C's build
# tree's generated/).
set -eu
src=$1 embed=$2 golden=$3 work=$4 world=${5:-}
generated=${6:-$(dirname "$embed")/../generated}
mkdir -p "$work"
libs="-lpng -lz -lcrypto -lcjson -lpthread -lm"
base="-std=c11 -ffp-contract=off -fno-fast-math -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -w"
fail=0
compile() { # name compiler flags... (records a skip when the compiler is missing)
    name=$1 cc=$2
    shift 2
    if ! command -v "$cc" >/dev/null 2>&1; then
        echo "skip $name: $cc not installed" > "$work/$name.status"
        return 0
    fi
    # shellcheck disable=SC2086
    if "$cc" $base "$@" -I"$src/gen" -I"$generated" "$src"/gen/*.c "$embed" "$src/tests/golden/golden_driver.c" \
            $libs -o "$work/driver-$name" 2> "$work/$name.log"; then
        echo built > "$work/$name.status"
    else
        echo "compile error" > "$work/$name.status"
    fi
}
check() { # name
    name=$1
    status=$(cat "$work/$name.status")
    case $status in
    skip*) echo "$status"; return 0 ;;
    built) ;;
    *) echo "FAIL $name: $status:"; cat "$work/$name.log"; fail=1; return 0 ;;
    esac
    if ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1 "$work/driver-$name" 2 \
            > "$work/$name.txt" 2> "$work/$name.err" && diff -q "$golden" "$work/$name.txt" >/dev/null; then
        echo "ok   $name"
        ran=$((ran + 1))
    else
        echo "FAIL $name: digests differ from the golden file"; cat "$work/$name.err"
        diff -u "$golden" "$work/$name.txt" | head -20 || true
        fail=1
    fi
    [ -n "$world" ] || return 0
    if ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1 "$work/driver-$name" 2 --world \
            > "$work/$name.world.txt" 2> "$work/$name.world.err" && diff -q "$world" "$work/$name.world.txt" >/dev/null; then
        echo "ok   $name (world tiles)"
    else
        echo "FAIL $name: world digests differ from the golden file"; cat "$work/$name.world.err"
        diff -u "$world" "$work/$name.world.txt" | head -20 || true
        fail=1
    fi
}
rm -f "$work"/*.status
# two compiles at a time (the CI machine has two cores)
compile gcc-O0 gcc -O0 & compile gcc-O2 gcc -O2 & wait
compile gcc-O3 gcc -O3 & compile gcc-O3-native gcc -O3 -march=native & wait
compile clang-O0 clang -O0 & compile clang-O2 clang -O2 & wait
compile clang-O3 clang -O3 & compile gcc-O1-asan-ubsan gcc -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=undefined & wait
ran=0
for n in gcc-O0 gcc-O2 gcc-O3 gcc-O3-native clang-O0 clang-O2 clang-O3 gcc-O1-asan-ubsan; do
    check "$n"
done
[ "$ran" -ge 2 ] || { echo "FAIL: fewer than two builds ran"; exit 1; }
exit $fail
