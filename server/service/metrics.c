/* metrics.c - counters and histograms with C11 atomics, Prometheus text. */
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "metrics.h"
#include "ug.h"

/* The statuses the server answers with; anything else counts as "other". */
static const unsigned status_codes[] = {200, 201, 204, 304, 400, 401, 403, 404, 405, 406, 411, 413,
                                        414, 415, 422, 429, 500, 503, 507};
#define N_STATUS (sizeof status_codes / sizeof status_codes[0] + 1)

/* Latency buckets, seconds (upper bounds; +Inf implied). */
static const double lat_bounds[] = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                    0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};
#define N_LAT (sizeof lat_bounds / sizeof lat_bounds[0])

typedef struct histo {
    atomic_uint_fast64_t bucket[N_LAT + 1];
    atomic_uint_fast64_t count;
    atomic_uint_fast64_t sum_us;   /* microseconds */
} histo;

struct svc_metrics {
    const char *route_names[SVC_METRICS_MAX_ROUTES + 1];   /* borrowed; the last is "other" */
    size_t nroutes;
    atomic_uint_fast64_t requests[SVC_METRICS_MAX_ROUTES + 1][N_STATUS];
    histo latency[SVC_METRICS_MAX_ROUTES + 1];
    atomic_uint_fast64_t cache_hits, cache_misses;
    atomic_uint_fast64_t generations, generation_failures, generation_refused;
    atomic_uint_fast64_t generation_rejected;
    histo generation;
    atomic_uint_fast64_t tile_generations, tile_generation_failures, tile_refused, tile_rejected;
    histo tile_generation;
    atomic_uint_fast64_t render_hits, renders, render_failures, render_rejected;
    histo render;
    atomic_uint_fast64_t glbs, glb_failures;
    histo glb;
    atomic_uint_fast64_t upload_rejected;
};

svc_metrics *svc_metrics_create(const char *const *labels, size_t n)
{
    svc_metrics *m = calloc(1, sizeof *m);   /* all-zero bits is a valid atomic 0 here */
    if (!m)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        size_t j = 0;
        while (j < m->nroutes && strcmp(m->route_names[j], labels[i]))
            j++;
        if (j == m->nroutes && m->nroutes < SVC_METRICS_MAX_ROUTES && strcmp(labels[i], "other"))
            m->route_names[m->nroutes++] = labels[i];
    }
    m->route_names[m->nroutes] = "other";
    return m;
}

void svc_metrics_destroy(svc_metrics *m)
{
    free(m);
}

static void histo_add(histo *h, double seconds)
{
    size_t i = 0;
    while (i < N_LAT && seconds > lat_bounds[i])
        i++;
    atomic_fetch_add_explicit(&h->bucket[i], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&h->count, 1, memory_order_relaxed);
    double us = seconds * 1e6;
    atomic_fetch_add_explicit(&h->sum_us, us > 0 ? (uint_fast64_t)us : 0, memory_order_relaxed);
}

void svc_metrics_request(svc_metrics *m, const char *label, unsigned status, double seconds)
{
    if (!m)
        return;
    size_t route = 0;
    while (route < m->nroutes && (!label || strcmp(m->route_names[route], label)))
        route++;
    size_t si = N_STATUS - 1;
    for (size_t i = 0; i + 1 < N_STATUS; i++)
        if (status_codes[i] == status) {
            si = i;
            break;
        }
    atomic_fetch_add_explicit(&m->requests[route][si], 1, memory_order_relaxed);
    histo_add(&m->latency[route], seconds);
}

void svc_metrics_cache_hit(svc_metrics *m) { atomic_fetch_add(&m->cache_hits, 1); }
void svc_metrics_cache_miss(svc_metrics *m) { atomic_fetch_add(&m->cache_misses, 1); }
void svc_metrics_render_cache_hit(svc_metrics *m) { atomic_fetch_add(&m->render_hits, 1); }
void svc_metrics_render_rejected(svc_metrics *m) { atomic_fetch_add(&m->render_rejected, 1); }
void svc_metrics_upload_rejected(svc_metrics *m) { atomic_fetch_add(&m->upload_rejected, 1); }
void svc_metrics_generation_refused(svc_metrics *m) { atomic_fetch_add(&m->generation_refused, 1); }

void svc_metrics_generation_rejected(svc_metrics *m) { atomic_fetch_add(&m->generation_rejected, 1); }
void svc_metrics_tile_refused(svc_metrics *m) { atomic_fetch_add(&m->tile_refused, 1); }
void svc_metrics_tile_rejected(svc_metrics *m) { atomic_fetch_add(&m->tile_rejected, 1); }

void svc_metrics_tile_generation(svc_metrics *m, double seconds, int ok)
{
    if (ok) {
        atomic_fetch_add(&m->tile_generations, 1);
        histo_add(&m->tile_generation, seconds);
    } else {
        atomic_fetch_add(&m->tile_generation_failures, 1);
    }
}

void svc_metrics_generation(svc_metrics *m, double seconds, int ok)
{
    if (ok) {
        atomic_fetch_add(&m->generations, 1);
        histo_add(&m->generation, seconds);
    } else {
        atomic_fetch_add(&m->generation_failures, 1);
    }
}

void svc_metrics_render(svc_metrics *m, double seconds, int ok)
{
    if (ok) {
        atomic_fetch_add(&m->renders, 1);
        histo_add(&m->render, seconds);
    } else {
        atomic_fetch_add(&m->render_failures, 1);
    }
}

void svc_metrics_glb(svc_metrics *m, double seconds, int ok)
{
    if (ok) {
        atomic_fetch_add(&m->glbs, 1);
        histo_add(&m->glb, seconds);
    } else {
        atomic_fetch_add(&m->glb_failures, 1);
    }
}

uint64_t svc_metrics_generations(const svc_metrics *m)
{
    return atomic_load(&((svc_metrics *)m)->generations);
}

uint64_t svc_metrics_tile_generations(const svc_metrics *m)
{
    return atomic_load(&((svc_metrics *)m)->tile_generations);
}

/* ---------------------------------------------------------- text output */

typedef struct sbuf {
    char *p;
    size_t len, cap;
    int oom;
} sbuf;

static void sb_printf(sbuf *b, const char *fmt, ...)
{
    if (b->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->p + b->len, b->cap - b->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->oom = 1;
            return;
        }
        if ((size_t)n < b->cap - b->len) {
            b->len += (size_t)n;
            return;
        }
        size_t nc = b->cap * 2 + (size_t)n + 1;
        char *np = realloc(b->p, nc);
        if (!np) {
            b->oom = 1;
            return;
        }
        b->p = np;
        b->cap = nc;
    }
}

static uint64_t ld(const atomic_uint_fast64_t *a)
{
    return (uint64_t)atomic_load_explicit((atomic_uint_fast64_t *)a, memory_order_relaxed);
}

static void histo_text(sbuf *b, const char *name, const char *labels, const histo *h)
{
    uint64_t cum = 0;
    const char *sep = labels[0] ? "," : "";
    for (size_t i = 0; i < N_LAT; i++) {
        cum += ld(&h->bucket[i]);
        sb_printf(b, "%s_bucket{%s%sle=\"%g\"} %llu\n", name, labels, sep, lat_bounds[i],
                  (unsigned long long)cum);
    }
    cum += ld(&h->bucket[N_LAT]);
    sb_printf(b, "%s_bucket{%s%sle=\"+Inf\"} %llu\n", name, labels, sep, (unsigned long long)cum);
    if (labels[0]) {
        sb_printf(b, "%s_sum{%s} %.6f\n", name, labels, (double)ld(&h->sum_us) / 1e6);
        sb_printf(b, "%s_count{%s} %llu\n", name, labels, (unsigned long long)ld(&h->count));
    } else {
        sb_printf(b, "%s_sum %.6f\n", name, (double)ld(&h->sum_us) / 1e6);
        sb_printf(b, "%s_count %llu\n", name, (unsigned long long)ld(&h->count));
    }
}

static void counter(sbuf *b, const char *name, const char *help, uint64_t v)
{
    sb_printf(b, "# HELP %s %s\n# TYPE %s counter\n%s %llu\n", name, help, name, name,
              (unsigned long long)v);
}

static void gauge(sbuf *b, const char *name, const char *help, uint64_t v)
{
    sb_printf(b, "# HELP %s %s\n# TYPE %s gauge\n%s %llu\n", name, help, name, name,
              (unsigned long long)v);
}

char *svc_metrics_text_of(const svc_metrics *m, const svc_metrics_gauges *g)
{
    sbuf b = {malloc(16384), 0, 16384, 0};
    if (!b.p)
        return NULL;
    b.p[0] = 0;
    sb_printf(&b, "# HELP understory_build_info Generator version of this server.\n"
                  "# TYPE understory_build_info gauge\nunderstory_build_info{version=\"%s\"} 1\n",
              UG_GENERATOR_VERSION);
    sb_printf(&b, "# HELP understory_http_requests_total HTTP requests by route and status.\n"
                  "# TYPE understory_http_requests_total counter\n");
    for (size_t r = 0; r <= m->nroutes; r++)
        for (size_t s = 0; s < N_STATUS; s++) {
            uint64_t v = ld(&m->requests[r][s]);
            if (!v)
                continue;
            if (s + 1 < N_STATUS)
                sb_printf(&b, "understory_http_requests_total{route=\"%s\",status=\"%u\"} %llu\n",
                          m->route_names[r], status_codes[s], (unsigned long long)v);
            else
                sb_printf(&b, "understory_http_requests_total{route=\"%s\",status=\"other\"} %llu\n",
                          m->route_names[r], (unsigned long long)v);
        }
    sb_printf(&b, "# HELP understory_http_request_duration_seconds Request latency by route "
                  "(first byte of the request to the last byte of the response).\n"
                  "# TYPE understory_http_request_duration_seconds histogram\n");
    for (size_t r = 0; r <= m->nroutes; r++) {
        if (!ld(&m->latency[r].count))
            continue;
        char lab[64];
        snprintf(lab, sizeof lab, "route=\"%s\"", m->route_names[r]);
        histo_text(&b, "understory_http_request_duration_seconds", lab, &m->latency[r]);
    }
    counter(&b, "understory_scene_cache_hits_total", "Scene lookups served from the cache.",
            ld(&m->cache_hits));
    counter(&b, "understory_scene_cache_misses_total",
            "Scene lookups that had to generate (or wait for another request's generation "
            "to finish: those count as hits).", ld(&m->cache_misses));
    counter(&b, "understory_cache_evictions_total", "Entries evicted from the cache.",
            g ? g->cache_evictions : 0);
    gauge(&b, "understory_cache_bytes", "Bytes held by the cache (scenes, blobs, maps, renders).",
          g ? g->cache_bytes : 0);
    gauge(&b, "understory_cache_held_bytes",
          "Bytes of entries evicted while in use, resident until released (counted in the budget).",
          g ? g->cache_held : 0);
    gauge(&b, "understory_cache_entries", "Entries in the cache.", g ? g->cache_entries : 0);
    gauge(&b, "understory_cache_capacity_bytes", "Configured cache size (--cache-mb).",
          g ? g->cache_capacity : 0);
    counter(&b, "understory_scene_generations_total", "Scenes generated.", ld(&m->generations));
    counter(&b, "understory_scene_generation_failures_total", "Scene generations that failed.",
            ld(&m->generation_failures));
    counter(&b, "understory_scene_generation_refused_total",
            "Scene requests refused with 422: generation cost over --max-scene-cost.",
            ld(&m->generation_refused));
    counter(&b, "understory_scene_generation_rejected_total",
            "Scene generations refused with 503: the generation queue was full.",
            ld(&m->generation_rejected));
    sb_printf(&b, "# HELP understory_scene_generation_seconds Scene generation time.\n"
                  "# TYPE understory_scene_generation_seconds histogram\n");
    histo_text(&b, "understory_scene_generation_seconds", "", &m->generation);
    counter(&b, "understory_tile_generations_total",
            "World tiles generated (for tile requests and world renders).", ld(&m->tile_generations));
    counter(&b, "understory_tile_generation_failures_total", "World tile generations that failed.",
            ld(&m->tile_generation_failures));
    counter(&b, "understory_tile_generation_refused_total",
            "Tile requests and world renders refused with 422: a tile's generation cost over --max-scene-cost.",
            ld(&m->tile_refused));
    counter(&b, "understory_tile_generation_rejected_total",
            "Tile requests and world renders refused with 503: the generation queue was full.",
            ld(&m->tile_rejected));
    sb_printf(&b, "# HELP understory_tile_generation_seconds World tile generation time.\n"
                  "# TYPE understory_tile_generation_seconds histogram\n");
    histo_text(&b, "understory_tile_generation_seconds", "", &m->tile_generation);
    gauge(&b, "understory_generation_queue_depth",
          "Generation jobs (scenes, tiles, world renders' tiles) queued or running.",
          g ? g->gen_queue_depth : 0);
    gauge(&b, "understory_generation_queue_capacity", "Generation queue size (--gen-queue).",
          g ? g->gen_queue_capacity : 0);
    gauge(&b, "understory_generations_running", "Generation jobs running now.", g ? g->gen_running : 0);
    gauge(&b, "understory_generation_workers", "Generation threads (--gen-workers).", g ? g->gen_workers : 0);
    gauge(&b, "understory_stored_maps", "Uploaded maps in the store.", g ? g->maps_count : 0);
    gauge(&b, "understory_stored_map_bytes", "Bytes of uploaded maps in the store.",
          g ? g->maps_bytes : 0);
    gauge(&b, "understory_stored_recipes", "Uploaded recipes in the store.", g ? g->recipes_count : 0);
    gauge(&b, "understory_stored_recipe_bytes", "Bytes of uploaded recipes in the store.",
          g ? g->recipes_bytes : 0);
    counter(&b, "understory_uploads_rejected_too_large_total", "Uploads refused with 413.",
            ld(&m->upload_rejected));
    counter(&b, "understory_render_cache_hits_total", "Render and GLB requests served from the cache or joining one in progress.",
            ld(&m->render_hits));
    counter(&b, "understory_renders_total", "Renders completed.", ld(&m->renders));
    counter(&b, "understory_render_failures_total", "Renders that failed.", ld(&m->render_failures));
    counter(&b, "understory_render_rejected_total", "Render requests refused (queue full).",
            ld(&m->render_rejected));
    sb_printf(&b, "# HELP understory_render_seconds Render + PNG encode time on a render thread.\n"
                  "# TYPE understory_render_seconds histogram\n");
    histo_text(&b, "understory_render_seconds", "", &m->render);
    counter(&b, "understory_glb_exports_total", "Binary glTF exports completed (scene.glb).", ld(&m->glbs));
    counter(&b, "understory_glb_failures_total", "Binary glTF exports that failed.", ld(&m->glb_failures));
    sb_printf(&b, "# HELP understory_glb_seconds Ground bake + GLB write time on a render thread.\n"
                  "# TYPE understory_glb_seconds histogram\n");
    histo_text(&b, "understory_glb_seconds", "", &m->glb);
    gauge(&b, "understory_render_queue_depth", "Render jobs waiting or running.",
          g ? g->render_queue_depth : 0);
    gauge(&b, "understory_render_queue_capacity", "Render queue size (--render-queue).",
          g ? g->render_queue_capacity : 0);
    gauge(&b, "understory_render_threads_ready", "Render threads with a working context.",
          g ? g->render_threads_ready : 0);
    gauge(&b, "understory_http_inflight_requests", "Requests being processed.",
          g ? g->inflight_requests : 0);
    gauge(&b, "understory_http_connections", "Connections open.", g ? g->connections : 0);
    if (g && g->memory_names) {
        gauge(&b, "understory_memory_budget_bytes",
              "The memory budget: the sum of the parts' limits (docs/api.md, Memory).", g->memory_budget);
        for (int i = 0; i < SVC_METRICS_MEM_PARTS; i++) {
            char name[96], help[160];
            snprintf(name, sizeof name, "understory_memory_%s_bytes", g->memory_names[i]);
            snprintf(help, sizeof help, "Memory of the budget's part '%s' in use now (estimate).",
                     g->memory_names[i]);
            gauge(&b, name, help, g->memory_used[i]);
            snprintf(name, sizeof name, "understory_memory_%s_limit_bytes", g->memory_names[i]);
            snprintf(help, sizeof help, "The bound of the budget's part '%s'.", g->memory_names[i]);
            gauge(&b, name, help, g->memory_limit[i]);
        }
    }
    if (b.oom) {
        free(b.p);
        return NULL;
    }
    return b.p;
}
