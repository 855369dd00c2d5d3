/* err.c - the error-message convention of every module (ug_errf, ug.h). */
#include <stdarg.h>
#include <stdio.h>

#include "ug.h"

void ug_errf(char *err, const char *fmt, ...)
{
    if (!err)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, UG_ERR_SIZE, fmt, ap);
    va_end(ap);
}
