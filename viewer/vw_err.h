/*
 * vw_err.h - error messages of the viewer: one line into a caller's buffer of
 * UG_ERR_SIZE bytes, cut off (not overflowing) when too long.
 */
#ifndef VW_ERR_H
#define VW_ERR_H

#include <stdarg.h>
#include <stdio.h>

#include "ug.h"

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static inline void vw_errf(char *err, const char *fmt, ...)
{
    if (!err)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, UG_ERR_SIZE, fmt, ap);
    va_end(ap);
}

#endif
