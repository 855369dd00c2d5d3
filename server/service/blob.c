/* blob.c - shared immutable byte buffers (svc.h). */
#include <stdatomic.h>
#include <stdlib.h>

#include "svc_internal.h"

struct svc_blob {
    atomic_int refs;
    size_t len;
    uint8_t *data;
};

svc_blob *svc__blob_new(uint8_t *data, size_t len)
{
    svc_blob *b = malloc(sizeof *b);
    if (!b) {
        free(data);
        return NULL;
    }
    atomic_init(&b->refs, 1);
    b->len = len;
    b->data = data;
    return b;
}

const uint8_t *svc_blob_data(const svc_blob *b) { return b->data; }
size_t svc_blob_len(const svc_blob *b) { return b->len; }
void svc_blob_ref(svc_blob *b) { atomic_fetch_add(&b->refs, 1); }

void svc_blob_unref(void *v)
{
    svc_blob *b = v;
    if (b && atomic_fetch_sub(&b->refs, 1) == 1) {
        free(b->data);
        free(b);
    }
}
