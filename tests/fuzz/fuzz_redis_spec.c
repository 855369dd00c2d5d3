/* fuzz_redis_spec.c - libFuzzer target for svc_store_redis_parse_spec (the
 * --store redis://HOST:PORT[/DB] spec; server/service/store_redis.c, parser only,
 * built without hiredis). Properties: no crash or overflow; a rejected spec
 * has a message; an accepted one gives a host of 1..SVC_REDIS_HOST_MAX bytes
 * of the allowed characters, port 1..65535, db 0..999999, and the spec
 * written back from them parses to the same values. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "store.h"
#include "ug.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int host_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '-' || c == '_' || c == ':';
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 4096)
        return 0;
    char *spec = malloc(size + 1);
    if (!spec)
        return 0;
    memcpy(spec, data, size);
    spec[size] = 0;
    char host[SVC_REDIS_HOST_MAX + 1], err[UG_ERR_SIZE];
    int port = -1, db = -1;
    err[0] = 0;
    if (svc_store_redis_parse_spec(spec, host, &port, &db, err) != 0) {
        if (!err[0] || !memchr(err, 0, sizeof err))
            abort();
        free(spec);
        return 0;
    }
    size_t hl = strnlen(host, sizeof host);
    if (hl == 0 || hl > SVC_REDIS_HOST_MAX || port < 1 || port > 65535 || db < 0 || db > 999999)
        abort();
    for (size_t i = 0; i < hl; i++)
        if (!host_char(host[i]))
            abort();
    char again[SVC_REDIS_HOST_MAX + 64], host2[SVC_REDIS_HOST_MAX + 1];
    int v6 = strchr(host, ':') != NULL || strncmp(spec + 8, "[", 1) == 0;
    snprintf(again, sizeof again, v6 ? "redis://[%s]:%d/%d" : "redis://%s:%d/%d", host, port, db);
    int port2 = -1, db2 = -1;
    if (svc_store_redis_parse_spec(again, host2, &port2, &db2, err) != 0 || strcmp(host, host2) ||
        port != port2 || db != db2)
        abort();
    free(spec);
    return 0;
}
