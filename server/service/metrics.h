/*
 * metrics.h - the server's counters, exported as Prometheus text
 * (GET /metrics). Lock-free: every function may be called from any thread.
 * One instance per server, created by svc_metrics_create and passed around
 * (no globals).
 */
#ifndef SVC_METRICS_H
#define SVC_METRICS_H

#include <stddef.h>
#include <stdint.h>

#define SVC_METRICS_MAX_ROUTES 64   /* distinct route labels (SVC_MAX_ROUTE_LABELS) */

typedef struct svc_metrics svc_metrics;

/* Values read at export time from other modules (cache, store, renderer). */
#define SVC_METRICS_MEM_PARTS 7   /* SVC_MEM_PARTS (svc.h; svc.c checks they agree) */
typedef struct svc_metrics_gauges {
    uint64_t cache_bytes, cache_held, cache_entries, cache_capacity, cache_evictions;
    uint64_t maps_count, maps_bytes, recipes_count, recipes_bytes;
    uint64_t render_queue_depth, render_queue_capacity, render_threads_ready;
    uint64_t gen_queue_depth, gen_queue_capacity, gen_running, gen_workers;
    uint64_t inflight_requests, connections;
    /* the memory budget by part (names: svc_memory_part_names) */
    uint64_t memory_used[SVC_METRICS_MEM_PARTS], memory_limit[SVC_METRICS_MEM_PARTS], memory_budget;
    const char *const *memory_names;
} svc_metrics_gauges;

/* labels: the route labels of the request counters (the HTTP route
 * table's metric names, deduplicated here; at most SVC_METRICS_MAX_ROUTES),
 * plus "other" for requests no route matched. NULL on out of memory. */
svc_metrics *svc_metrics_create(const char *const *labels, size_t n);
void svc_metrics_destroy(svc_metrics *m);   /* NULL ok */

/* One finished request: route label (NULL or unknown = "other"), HTTP
 * status, wall time in seconds. */
void svc_metrics_request(svc_metrics *m, const char *route, unsigned status, double seconds);
/* Scene cache lookups (scene entries only) and generations. */
void svc_metrics_cache_hit(svc_metrics *m);
void svc_metrics_cache_miss(svc_metrics *m);
void svc_metrics_generation(svc_metrics *m, double seconds, int ok);
void svc_metrics_generation_refused(svc_metrics *m);   /* over the cost ceiling */
void svc_metrics_generation_rejected(svc_metrics *m);  /* the generation queue full */
/* World tiles' generations (a tile request's or a world render's), their
 * refusals by cost (422) and by the queue (503: a tile request, or a world
 * render whose tiles could not be queued). */
void svc_metrics_tile_generation(svc_metrics *m, double seconds, int ok);
void svc_metrics_tile_refused(svc_metrics *m);
void svc_metrics_tile_rejected(svc_metrics *m);
/* Render PNG cache and renders. */
void svc_metrics_render_cache_hit(svc_metrics *m);
void svc_metrics_render(svc_metrics *m, double seconds, int ok);
void svc_metrics_render_rejected(svc_metrics *m);   /* queue full */
/* GLB exports (scene.glb) on the render threads; their cache hits, joins
 * and refusals count with the renders' above. */
void svc_metrics_glb(svc_metrics *m, double seconds, int ok);
void svc_metrics_upload_rejected(svc_metrics *m);   /* 413 */

/* Read back (tests, logs). */
uint64_t svc_metrics_generations(const svc_metrics *m);
uint64_t svc_metrics_tile_generations(const svc_metrics *m);

/* Prometheus text exposition format 0.0.4; malloc'd NUL-terminated. */
char *svc_metrics_text_of(const svc_metrics *m, const svc_metrics_gauges *g);

#endif
