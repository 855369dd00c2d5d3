/* status.c - service statuses as HTTP answers: the one table (api.h). The
 * error codes here and in http_layer_codes are the ones docs/api.md lists
 * (a test compares them). */
#include "api.h"

static const struct {
    svc_status st;
    unsigned http;
    const char *code;
} statuses[] = {
    {SVC_NOT_FOUND, 404, "not_found"},
    {SVC_BAD_ID, 404, "not_found"},
    {SVC_EMPTY, 400, "empty_body"},
    {SVC_NOT_PNG, 415, "not_png"},
    {SVC_BAD_PNG, 422, "bad_png"},
    {SVC_BAD_RECIPE, 422, "invalid_recipe"},
    {SVC_GEN_FAILED, 422, "generation_failed"},
    {SVC_QUOTA, 507, "quota_exceeded"},
    {SVC_STORE_DOWN, 503, "store_unavailable"},
    {SVC_STORE_FAILED, 500, "store_error"},
    {SVC_NOMEM, 503, "unavailable"},
    {SVC_RENDER_UNAVAILABLE, 503, "render_unavailable"},
    {SVC_RENDER_BUSY, 503, "render_queue_full"},
    {SVC_RENDER_FAILED, 500, "render_failed"},
    {SVC_ASSETS_UNAVAILABLE, 503, "assets_unavailable"},
    {SVC_INTERNAL, 500, "internal_error"},
    {SVC_DISK_FULL, 507, "insufficient_storage"},
    {SVC_GEN_BUSY, 503, "generation_queue_full"},
    {SVC_TOO_COSTLY, 422, "scene_too_costly"},
    {SVC_RENDER_TOO_LARGE, 422, "render_too_large"},
    {SVC_BUSY, 503, "unavailable"},
    {SVC_BAD_TYPE, 415, "unsupported_media_type"},
    {SVC_BAD_ASSET, 422, "bad_asset"},
    {SVC_BAD_PACK, 422, "invalid_pack"},
    {SVC_MISSING_FILE, 422, "missing_file"},
};
#define NSTATUSES (sizeof statuses / sizeof statuses[0])

/* The codes of the table above plus those the handlers use themselves. */
const char *const api_error_codes[] = {
    "not_found", "empty_body", "not_png", "bad_png", "invalid_recipe", "generation_failed",
    "quota_exceeded", "store_unavailable", "store_error", "unavailable", "render_unavailable",
    "render_queue_full", "render_failed", "assets_unavailable", "internal_error",
    "insufficient_storage", "generation_queue_full", "scene_too_costly", "render_too_large",
    "bad_seed", "bad_parameter", "unknown_kind", "unsupported_media_type",
    "bad_asset", "invalid_pack", "missing_file", "bad_tile", NULL,
};

unsigned api_http_status(svc_status st)
{
    for (size_t i = 0; i < NSTATUSES; i++)
        if (statuses[i].st == st)
            return statuses[i].http;
    return 500;
}

http_outcome api_fail(http_req *r, svc_status st, const char *msg)
{
    for (size_t i = 0; i < NSTATUSES; i++)
        if (statuses[i].st == st)
            return http_reply_error_retry(r, statuses[i].http, statuses[i].code,
                                          statuses[i].http == 503 ? svc_retry_after(api_svc(r), st) : 0,
                                          "%s", msg);
    return http_reply_error(r, 500, "internal_error", "%s", msg);
}
