/*
 * srv_metrics.h - the server's counters, exported as Prometheus text
 * (GET /metrics). Lock-free: every function may be called from any thread.
 * A single process-wide instance is created by srv_metrics_create and passed
 * around (no globals).
 */
#ifndef SRV_METRICS_H
#define SRV_METRICS_H

#include <stddef.h>
#include <stdint.h>

/* Route labels (the "route" label of the request counters). */
typedef enum srv_route {
    SRV_ROUTE_ROOT = 0, SRV_ROUTE_WEB, SRV_ROUTE_VENDOR, SRV_ROUTE_ASSETS,
    SRV_ROUTE_HEALTHZ, SRV_ROUTE_READYZ, SRV_ROUTE_METRICS, SRV_ROUTE_OPENAPI,
    SRV_ROUTE_MAPS, SRV_ROUTE_MAP, SRV_ROUTE_RECIPES, SRV_ROUTE_RECIPE,
    SRV_ROUTE_SCENE, SRV_ROUTE_BLOB, SRV_ROUTE_RENDER, SRV_ROUTE_OTHER,
    SRV_ROUTE_COUNT
} srv_route;

const char *srv_route_name(srv_route r);

typedef struct srv_metrics srv_metrics;

/* Values read at export time from other modules (cache, store, renderer). */
typedef struct srv_metrics_gauges {
    uint64_t cache_bytes, cache_entries, cache_capacity, cache_evictions;
    uint64_t maps_count, maps_bytes, recipes_count, recipes_bytes;
    uint64_t render_queue_depth, render_queue_capacity, render_threads_ready;
    uint64_t inflight_requests;
} srv_metrics_gauges;

srv_metrics *srv_metrics_create(void);
void srv_metrics_destroy(srv_metrics *m);   /* NULL ok */

/* One finished request: route, HTTP status, wall time in seconds. */
void srv_metrics_request(srv_metrics *m, srv_route route, unsigned status, double seconds);
/* Scene cache lookups (scene entries only) and generations. */
void srv_metrics_cache_hit(srv_metrics *m);
void srv_metrics_cache_miss(srv_metrics *m);
void srv_metrics_generation(srv_metrics *m, double seconds, int ok);
/* Render PNG cache and renders. */
void srv_metrics_render_cache_hit(srv_metrics *m);
void srv_metrics_render(srv_metrics *m, double seconds, int ok);
void srv_metrics_render_rejected(srv_metrics *m);   /* queue full */
void srv_metrics_upload_rejected(srv_metrics *m);   /* 413 */

/* Read back (tests, logs). */
uint64_t srv_metrics_generations(const srv_metrics *m);

/* Prometheus text exposition format 0.0.4; malloc'd NUL-terminated. */
char *srv_metrics_text(const srv_metrics *m, const srv_metrics_gauges *g);

#endif
