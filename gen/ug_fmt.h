/* ug_fmt.h - private to the generation library: canonical number text for
 * JSON output (recipes, manifests). */
#ifndef UG_FMT_H
#define UG_FMT_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The canonical text of a float32: integers (|v| < 2^53) without exponent
 * or point, otherwise the fewest significant digits (1..9, "%.Ng") that
 * read back (strtof, correctly rounded) as the same float. -0 and
 * non-finite values are written "0". Deterministic with glibc's correctly
 * rounded printf. */
static inline void ug__fmt_float(float v, char out[32])
{
    if (v == 0.0f || !isfinite(v)) {
        strcpy(out, "0");
        return;
    }
    double d = (double)v;
    if (fabs(d) < 9007199254740992.0 && d == floor(d)) {
        snprintf(out, 32, "%.0f", d);
        return;
    }
    for (int p = 1; p <= 9; p++) {
        snprintf(out, 32, "%.*g", p, d);
        if (strtof(out, NULL) == v)
            return;
    }
}

#endif
