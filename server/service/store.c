/* store.c - dispatch of the store interface to its backend (store.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "store.h"
#include "ug.h"

struct svc_store {
    const svc_store_ops *ops;
    void *self;
};

svc_store *svc_store_open(const svc_store_desc *desc, char *err)
{
    const svc_store_ops *ops = NULL;
    void *self;
    if (!desc) {
        ug_errf(err, "store: no description");
        return NULL;
    }
    if (!desc->spec || !desc->spec[0] || !strncmp(desc->spec, "dir:", 4)) {
        self = svc_store_dir_open(desc, &ops, err);
    } else if (!strncmp(desc->spec, "redis://", 8)) {
        self = svc_store_redis_open(desc, &ops, err);
    } else {
        ug_errf(err, "store: unknown spec '%.100s' (expected empty for the data directory "
                "or redis://HOST:PORT[/DB])", desc->spec);
        return NULL;
    }
    if (!self || !ops)
        return NULL;
    svc_store *s = calloc(1, sizeof *s);
    if (!s) {
        ops->close(self);
        ug_errf(err, "store: out of memory");
        return NULL;
    }
    s->ops = ops;
    s->self = self;
    return s;
}

void svc_store_close(svc_store *s)
{
    if (!s)
        return;
    s->ops->close(s->self);
    free(s);
}

const char *svc_store_backend(const svc_store *s)
{
    return s ? s->ops->name : "none";
}

int svc_store_put(svc_store *s, svc_bucket b, const char *id, const void *data, size_t len, char *err)
{
    return s->ops->put(s->self, b, id, data, len, err);
}

int svc_store_get(svc_store *s, svc_bucket b, const char *id, uint8_t **data, size_t *len, char *err)
{
    return s->ops->get(s->self, b, id, data, len, err);
}

int svc_store_list(svc_store *s, svc_bucket b, char ***ids, size_t *n, char *err)
{
    return s->ops->list(s->self, b, ids, n, err);
}

int svc_store_stats(svc_store *s, svc_bucket b, size_t *count, uint64_t *bytes, char *err)
{
    return s->ops->stats(s->self, b, count, bytes, err);
}

void svc_store_free_list(char **ids, size_t n)
{
    if (!ids)
        return;
    for (size_t i = 0; i < n; i++)
        free(ids[i]);
    free(ids);
}

size_t svc_bucket_max_object(svc_bucket b)
{
    switch (b) {
    case SVC_BUCKET_MAPS: return UG_MAP_MAX_BYTES;
    case SVC_BUCKET_RECIPES: return UG_RECIPE_MAX_BYTES;
    case SVC_BUCKET_ASSET_FILES: return SVC_ASSET_FILE_MAX_BYTES;
    case SVC_BUCKET_PACKS: return SVC_PACK_MAX_BYTES;
    default: return 0;
    }
}

const char *svc_bucket_noun(svc_bucket b)
{
    static const char *const nouns[SVC_BUCKET_COUNT] = {"map", "recipe", "asset file", "pack"};
    return (unsigned)b < SVC_BUCKET_COUNT ? nouns[b] : "object";
}
