/* health.c - /healthz, /readyz, /metrics, /openapi.json (api.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "api.h"

int api_http_draining(const http_req *r);   /* api.c */
void api_http_figures(const http_req *r, svc_http_figures *f);
const char *api_openapi_etag(const http_req *r);

http_outcome api_healthz(http_req *r)
{
    svc_health h;
    svc_get_health(api_svc(r), &h);
    char buf[256];
    snprintf(buf, sizeof buf, "{\"status\":\"ok\",\"version\":\"%s\",\"uptime_s\":%.3f}\n",
             UG_GENERATOR_VERSION, h.uptime_s);
    return http_reply(r, 200, &(http_body){.type = "application/json", .data = buf,
                                           .len = strlen(buf), .mem = HTTP_MEM_COPY});
}

http_outcome api_readyz(http_req *r)
{
    svc_health h;
    svc_get_health(api_svc(r), &h);
    int stopping = api_http_draining(r);
    cJSON *root = cJSON_CreateObject();
    /* A store outage is shared by every replica: taking them all out of a
     * load balancer would stop the scenes that need no store (default map,
     * cached ones) too. So it reads "degraded" (200) like a missing renderer;
     * only starting and stopping are "not ready" (503). */
    cJSON_AddStringToObject(root, "status", stopping ? "stopping"
                                            : h.starting ? "starting"
                                            : h.store_ok && h.render_ok && h.assets_ok ? "ready"
                                                                                       : "degraded");
    cJSON_AddStringToObject(root, "version", UG_GENERATOR_VERSION);
    cJSON *st = cJSON_AddObjectToObject(root, "store");
    cJSON_AddStringToObject(st, "backend", h.store_backend);
    cJSON_AddBoolToObject(st, "available", h.store_ok);
    if (!h.store_ok)
        cJSON_AddStringToObject(st, "error", h.store_error);
    cJSON *rd = cJSON_AddObjectToObject(root, "render");
    cJSON_AddBoolToObject(rd, "available", h.render_ok);
    cJSON_AddStringToObject(rd, "backend", h.render_backend);
    cJSON_AddNumberToObject(rd, "threads", h.render_threads);
    if (!h.render_ok)
        cJSON_AddStringToObject(rd, "error", h.render_error);
    cJSON *as = cJSON_AddObjectToObject(root, "assets");
    cJSON_AddBoolToObject(as, "available", h.assets_ok);
    if (!h.assets_ok)
        cJSON_AddStringToObject(as, "error", h.assets_error);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return http_reply_json(r, !stopping && !h.starting ? 200 : 503, json, NULL, "no-store");
}

http_outcome api_metrics(http_req *r)
{
    svc_http_figures f;
    api_http_figures(r, &f);
    char *text = svc_metrics_text(api_svc(r), &f);
    if (!text)
        return http_reply_error(r, 503, NULL, "out of memory");
    return http_reply(r, 200, &(http_body){.type = "text/plain; version=0.0.4; charset=utf-8",
                                           .data = text, .len = strlen(text), .mem = HTTP_MEM_FREE,
                                           .compress = 1});
}

http_outcome api_openapi(http_req *r)
{
    return http_reply(r, 200, &(http_body){.type = "application/json", .data = srv_openapi_json,
                                           .len = srv_openapi_json_len, .etag = api_openapi_etag(r),
                                           .cache_control = API_CC_SHORT, .compress = 1});
}
