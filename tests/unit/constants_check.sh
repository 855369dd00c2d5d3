#!/bin/sh
# constants_check.sh MKCONSTANTS SRC_DIR WORK_DIR
# The committed web/js/constants.js is what tools/mkconstants makes from
# assets/constants.json (docs/rendering.md, "Shared constants"), and the
# check can fail: a changed value, or a hand edit of the module, is caught;
# a wrong document is refused with a message naming the field.
set -eu
mk=$1 src=$2 work=$3
mkdir -p "$work"
fail=0
ok() { echo "ok - $1"; }
bad() { echo "not ok - $1"; fail=1; }

if "$mk" --check-js "$src/web/js/constants.js" "$src/assets/constants.json"; then
    ok "web/js/constants.js is what assets/constants.json makes"
else
    bad "web/js/constants.js differs from what assets/constants.json makes"
fi

sed 's/"sky_rgb8": \[186,/"sky_rgb8": [187,/' "$src/assets/constants.json" > "$work/changed.json"
if cmp -s "$work/changed.json" "$src/assets/constants.json"; then
    bad "the test could not change the sky in a copy of the JSON"
elif "$mk" --check-js "$src/web/js/constants.js" "$work/changed.json" 2> "$work/changed.err"; then
    bad "a changed value in the JSON is not caught"
else
    ok "a changed value in the JSON is caught: $(cat "$work/changed.err")"
fi

sed 's/222/223/' "$src/web/js/constants.js" > "$work/edited.js"
if "$mk" --check-js "$work/edited.js" "$src/assets/constants.json" 2> /dev/null; then
    bad "a hand edit of the module is not caught"
else
    ok "a hand edit of the module is caught"
fi

sed 's/"variant": "flat"/"variant": "shiny"/' "$src/assets/constants.json" > "$work/wrong.json"
if "$mk" --c "$work/wrong.h" "$work/wrong.json" 2> "$work/wrong.err"; then
    bad "an unknown variant is accepted"
elif grep -q "materials.sapling.variant" "$work/wrong.err" && [ ! -e "$work/wrong.h" ]; then
    ok "an unknown variant is refused, nothing written: $(cat "$work/wrong.err")"
else
    bad "an unknown variant: unexpected message or output: $(cat "$work/wrong.err")"
fi

# the header made by the build is what the JSON makes now
"$mk" --c "$work/uc_constants.h" "$src/assets/constants.json"
grep -q '#define UC_SKY_RGB8 {186, 219, 222}' "$work/uc_constants.h" && ok "the header carries the sky" ||
    bad "the header lacks the sky"
exit $fail
