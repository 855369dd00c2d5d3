/* srv_store.c - dispatch of the store interface to its backend (srv_store.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_store.h"

struct srv_store {
    const srv_store_ops *ops;
    void *self;
};

srv_store *srv_store_open(const srv_store_desc *desc, char *err)
{
    const srv_store_ops *ops = NULL;
    void *self;
    if (!desc) {
        snprintf(err, 256, "store: no description");
        return NULL;
    }
    if (!desc->spec || !desc->spec[0] || !strncmp(desc->spec, "dir:", 4)) {
        self = srv_store_dir_open(desc, &ops, err);
    } else if (!strncmp(desc->spec, "redis://", 8)) {
        self = srv_store_redis_open(desc, &ops, err);
    } else {
        snprintf(err, 256, "store: unknown spec '%.100s' (expected empty for the data directory "
                 "or redis://HOST:PORT[/DB])", desc->spec);
        return NULL;
    }
    if (!self || !ops)
        return NULL;
    srv_store *s = calloc(1, sizeof *s);
    if (!s) {
        ops->close(self);
        snprintf(err, 256, "store: out of memory");
        return NULL;
    }
    s->ops = ops;
    s->self = self;
    return s;
}

void srv_store_close(srv_store *s)
{
    if (!s)
        return;
    s->ops->close(s->self);
    free(s);
}

const char *srv_store_backend(const srv_store *s)
{
    return s ? s->ops->name : "none";
}

int srv_store_put(srv_store *s, srv_bucket b, const char *id, const void *data, size_t len, char *err)
{
    return s->ops->put(s->self, b, id, data, len, err);
}

int srv_store_get(srv_store *s, srv_bucket b, const char *id, uint8_t **data, size_t *len, char *err)
{
    return s->ops->get(s->self, b, id, data, len, err);
}

int srv_store_list(srv_store *s, srv_bucket b, char ***ids, size_t *n, char *err)
{
    return s->ops->list(s->self, b, ids, n, err);
}

int srv_store_stats(srv_store *s, srv_bucket b, size_t *count, uint64_t *bytes, char *err)
{
    return s->ops->stats(s->self, b, count, bytes, err);
}

void srv_store_free_list(char **ids, size_t n)
{
    if (!ids)
        return;
    for (size_t i = 0; i < n; i++)
        free(ids[i]);
    free(ids);
}
