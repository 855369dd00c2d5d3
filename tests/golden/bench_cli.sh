#!/bin/sh
# bench_cli.sh UNDERSTORY: `understory bench` runs, prints the documented JSON
# keys, and rejects bad arguments with exit status 2. (Timings are reported by
# the `bench` label, never asserted.)
set -u
bin=$1
fail=0
out=$("$bin" bench --runs 3 --threads 2 --json) || { echo "FAIL: bench --json exited $?"; exit 1; }
for key in '"total"' '"stages"' '"median_ms"' '"min_ms"' '"max_ms"' '"height"' '"variant"' '"leaf_layer"' \
           '"foliage.sapling"' '"foliage.bush"' '"foliage.shrub"' '"foliage.tree"' \
           '"threads": 2' '"runs": 3' '"generator"'; do
    case $out in
    *"$key"*) ;;
    *) echo "FAIL: bench --json lacks $key"; fail=1 ;;
    esac
done
"$bin" bench --runs 2 --threads 1 > /dev/null || { echo "FAIL: bench (table) failed"; fail=1; }
for bad in "--runs 0" "--runs x" "--threads 0" "--threads 65" "--frobnicate" "--runs"; do
    # shellcheck disable=SC2086
    "$bin" bench $bad > /dev/null 2>&1
    rc=$?
    [ "$rc" -eq 2 ] || { echo "FAIL: bench $bad exited $rc, expected 2"; fail=1; }
done
[ $fail -eq 0 ] && echo "bench CLI ok"
exit $fail
