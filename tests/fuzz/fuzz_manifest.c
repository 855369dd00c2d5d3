/* fuzz_manifest.c - libFuzzer target for the viewer's decoders of server
 * answers: vw_manifest_parse (the scene manifest JSON), vw_manifest_resolve
 * (the blob URLs it names, against a manifest URL) and vw_http_error_message
 * (a server's JSON error body). Properties: no crash, leak or overflow; an
 * accepted manifest is within the library's limits and every declared blob
 * size matches its shape; a rejected one has a message; every output string
 * is NUL-terminated within its buffer. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"
#include "vw_http.h"
#include "vw_manifest.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_manifest(const vw_manifest *m)
{
    if (m->width < 1 || m->height < 1 || m->width > UG_MAX_GRID || m->height > UG_MAX_GRID)
        abort();
    if (!(m->extent[0] > 0.0f) || !(m->extent[1] > 0.0f))
        abort();
    if (strncmp(m->generator, "understory-gen/", 15) || !memchr(m->generator, 0, sizeof m->generator))
        abort();
    if (!m->map[0] || !memchr(m->map, 0, sizeof m->map) || !m->recipe[0] ||
        !memchr(m->recipe, 0, sizeof m->recipe))
        abort();
    size_t grid = (size_t)m->width * (size_t)m->height * 4u;
    for (int b = UG_BLOB_HEIGHT_F32; b <= UG_BLOB_LEAF_LAYER_F32; b++)
        if (m->blob[b].bytes != grid || !m->blob[b].url[0] ||
            !memchr(m->blob[b].url, 0, sizeof m->blob[b].url))
            abort();
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        const vw_manifest_blob *b = &m->blob[UG_BLOB_INSTANCES + k];
        if (m->count[k] < 0 || m->count[k] > UG_MAX_INSTANCES ||
            b->bytes != (size_t)m->count[k] * 64u || !b->url[0] || !memchr(b->url, 0, sizeof b->url))
            abort();
    }
}

static void resolve_all(const vw_manifest *m, const char *base)
{
    for (int b = 0; b < UG_BLOB_COUNT; b++) {
        if (b == UG_BLOB_HEIGHT_PNG)
            continue;
        char out[VW_URL_MAX + 512];
        if (vw_manifest_resolve(base, m->blob[b].url, out, sizeof out) == 0 &&
            !memchr(out, 0, sizeof out))
            abort();
        char small[24];  /* too small for most: must fail cleanly */
        if (vw_manifest_resolve(base, m->blob[b].url, small, sizeof small) == 0 &&
            strlen(small) >= sizeof small)
            abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* 1. the whole input as a manifest */
    vw_manifest *m = malloc(sizeof *m);
    if (!m)
        return 0;
    char err[UG_ERR_SIZE];
    err[0] = '\0';
    if (vw_manifest_parse((const char *)data, size, m, err) == 0) {
        check_manifest(m);
        resolve_all(m, "http://127.0.0.1:8080/v1/scenes/13?map=default");
        resolve_all(m, "http://h");
        resolve_all(m, "scenes/13");
    } else if (!err[0] || !memchr(err, 0, sizeof err)) {
        abort();
    }
    free(m);

    /* 2. the whole input as an error body, into a small and a large buffer */
    char msg[200], tiny[4];
    if (vw_http_error_message((const char *)data, size, msg, sizeof msg) == 0 &&
        !memchr(msg, 0, sizeof msg))
        abort();
    if (vw_http_error_message((const char *)data, size, tiny, sizeof tiny) == 0 &&
        !memchr(tiny, 0, sizeof tiny))
        abort();

    /* 3. "BASE\nURL": an arbitrary manifest URL and blob URL */
    const uint8_t *nl = memchr(data, '\n', size);
    if (nl && size < 8192) {
        size_t bl = (size_t)(nl - data), ul = size - bl - 1;
        char *base = malloc(bl + 1), *url = malloc(ul + 1);
        if (base && url) {
            memcpy(base, data, bl);
            base[bl] = 0;
            memcpy(url, nl + 1, ul);
            url[ul] = 0;
            char out[VW_URL_MAX + 512], small[16];
            if (vw_manifest_resolve(base, url, out, sizeof out) == 0 && !memchr(out, 0, sizeof out))
                abort();
            if (vw_manifest_resolve(base, url, small, sizeof small) == 0 &&
                strlen(small) >= sizeof small)
                abort();
        }
        free(base);
        free(url);
    }
    return 0;
}
