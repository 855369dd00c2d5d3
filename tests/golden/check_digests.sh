#!/bin/sh
# check_digests.sh DRIVER GOLDEN [ARGS...]: the driver's output (with 1 and 3
# threads, then ARGS, e.g. --world) must equal the golden digests byte for byte.
set -eu
driver=$1 golden=$2
shift 2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for t in 1 3; do
    "$driver" "$t" "$@" > "$tmp/out.txt"
    if ! diff -u "$golden" "$tmp/out.txt"; then
        echo "golden digests differ ($t threads; '-' golden, '+' this build)" >&2
        exit 1
    fi
done
echo "golden digests match: $(grep -vc '^#' "$golden") arrays"
