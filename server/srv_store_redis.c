/* PLACEHOLDER until the Redis backend lands (deployment work). */
#include <stdio.h>
#include "srv_store.h"
void *srv_store_redis_open(const srv_store_desc *desc, const srv_store_ops **ops, char *err)
{
    (void)desc; (void)ops;
    snprintf(err, 256, "redis store: not built yet");
    return NULL;
}
