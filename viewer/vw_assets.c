/* vw_assets.c - an asset pack fetched from the server (vw_assets.h). */
#include "vw_assets.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ur_image.h"
#include "ug.h"

int vw_assets_valid_id(const char *id)
{
    return ur_pack_is_id(id);
}

typedef struct fetch_ctx {
    const vw_http_desc *http;
    const char *server;
    size_t server_len;          /* without trailing slashes */
} fetch_ctx;

/* ur_file_fetch_fn: GET <server>/v1/assets/files/<id>; 1 for a 404. */
static int fetch_file(void *user, const char *id, uint8_t **data, size_t *len, char *err)
{
    const fetch_ctx *c = user;
    char url[2048];
    int n = snprintf(url, sizeof url, "%.*s/v1/assets/files/%s", (int)c->server_len, c->server, id);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(err, "asset file URL too long");
        return -1;
    }
    long status = 0;
    char e[UG_ERR_SIZE] = "";
    /* the largest file a pack may name: a texture or an OBJ of 16 MiB */
    if (vw_http_get(c->http, url, UR_IMAGE_MAX_BYTES, data, len, &status, e) == 0)
        return 0;
    ug_errf(err, "%s", e);
    return status == 404 ? 1 : -1;
}

int vw_assets_load(const vw_http_desc *http, const char *server, const char *pack_id, ur_assetset **out,
                   char *err)
{
    *out = NULL;
    if (!vw_assets_valid_id(pack_id)) {
        ug_errf(err, "--assets '%.80s': expected an asset pack id (64 lowercase hex digits)", pack_id);
        return -1;
    }
    fetch_ctx c = {.http = http, .server = server, .server_len = strlen(server)};
    while (c.server_len && server[c.server_len - 1] == '/')
        c.server_len--;
    char url[2048];
    int n = snprintf(url, sizeof url, "%.*s/v1/assets/packs/%s", (int)c.server_len, server, pack_id);
    if (n < 0 || (size_t)n >= sizeof url) {
        ug_errf(err, "asset pack URL too long");
        return -1;
    }
    uint8_t *json = NULL;
    size_t len = 0;
    char e[UG_ERR_SIZE] = "";
    if (vw_http_get(http, url, UR_PACK_MAX_BYTES, &json, &len, NULL, e)) {
        ug_errf(err, "asset pack: %s", e);
        return -1;
    }
    ur_pack pack;
    ug_status st = ur_pack_parse((const char *)json, len, &pack, e);
    free(json);
    if (st != UG_OK) {
        ug_errf(err, "asset pack %.12s...: GET %s: %s", pack_id, url, e);
        return -1;
    }
    ur_assetset_desc d = {.pack = &pack, .fetch = fetch_file, .fetch_user = &c};
    if (ur_assetset_create(&d, out, NULL, e) != UR_ASSET_OK) {
        ug_errf(err, "asset pack %.12s...: %s", pack_id, e);
        return -1;
    }
    return 0;
}
