/* world_params.h - the world routes' text inputs (world_params.c), shared
 * by api/worlds.c and the request fuzzer. All return 0, or -1 leaving *out
 * as it was. */
#ifndef API_WORLD_PARAMS_H
#define API_WORLD_PARAMS_H

#include <stdint.h>

/* A canonical decimal int64: "0", or an optional '-' and 1..19 digits
 * without a leading zero ("-0", "+1", "01", spaces refused). */
int api_parse_i64(const char *s, int64_t *out);
/* A finite double in plain decimal (ug_parse_float's syntax), <= 40 bytes. */
int api_parse_f64(const char *s, double *out);
/* "x,y,z": three api_parse_f64 values, the whole shorter than 128 bytes. */
int api_parse_vec3d(const char *s, double v[3]);

#endif
