/* memory.c - the memory budget: one bound per part of what the server
 * holds, and what each part holds now (svc.h, docs/api.md "Memory").
 *
 *   budget = base + cache + generation + render + connections + uploads + assets
 *
 *   base         the resident peak (VmHWM) once started: program, libraries,
 *                the GL driver, generated assets, the default map
 *   cache        --cache-mb (scenes with their blobs, decoded maps, renders;
 *                entries evicted while in use count until released)
 *   generation   --gen-memory-mb (the scratch of the generations running,
 *                svc_scene_scratch, and uploaded maps being decoded)
 *   render       render threads x svc_render_bytes(--max-render-pixels, the
 *                largest grid, the most instances): 48 B per pixel, 80 B per
 *                grid cell, 1 KiB per instance, 16 MiB; after a render over
 *                SVC_RENDER_KEEP_PIXELS / _CELLS the thread's GL context is
 *                made anew (the only way Mesa gives that memory back)
 *   connections  --max-connections x (--connection-memory + 4 KiB)
 *   uploads      --upload-memory-mb (request bodies being received)
 *   assets       --asset-cache-mb (decoded asset-pack files) + render threads
 *                x UR_DEFAULT_ASSET_BYTES (the packs each keeps uploaded; main
 *                memory with llvmpipe)
 *
 * Each part is enforced where it is spent: the cache evicts, generations
 * wait for memory or are refused, renders over the pixel budget are
 * refused, libmicrohttpd caps connections and their buffers, bodies over
 * the upload budget are refused. */
#include <stdio.h>
#include <string.h>

#include "svc_internal.h"

const char *const svc_memory_part_names[SVC_MEM_PARTS] = {"base",        "cache",       "generation",
                                                          "render",      "connections", "uploads",
                                                          "assets"};

uint64_t svc_render_bytes(uint64_t pixels, uint64_t cells, uint64_t instances)
{
    return pixels * SVC_RENDER_BYTES_PER_PIXEL + cells * SVC_RENDER_BYTES_PER_CELL +
           instances * SVC_RENDER_BYTES_PER_INSTANCE + SVC_RENDER_FIXED_BYTES;
}

uint64_t svc_max_render_pixels(const svc *s)
{
    return s->desc.max_render_pixels ? s->desc.max_render_pixels : 4096u * 4096u;
}

uint64_t svc_memory_peak_now(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f)
        return 0;
    char line[256];
    unsigned long long kb = 0;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "VmHWM: %llu kB", &kb) == 1)
            break;
    fclose(f);
    return (uint64_t)kb * 1024;
}

void svc_memory_get(svc *s, const svc_http_figures *http, svc_memory *m)
{
    memset(m, 0, sizeof *m);
    m->used[SVC_MEM_BASE] = m->limit[SVC_MEM_BASE] = atomic_load(&s->base_bytes);
    svc_cache_stats cs;
    svc_cache_get_stats(s->cache, &cs);
    m->used[SVC_MEM_CACHE] = cs.bytes + cs.held;
    m->limit[SVC_MEM_CACHE] = cs.capacity;
    svc_gen_pool_stats gs;
    svc_gen_pool_get_stats(s->gen, &gs);
    m->used[SVC_MEM_GENERATION] = gs.memory_used;
    m->limit[SVC_MEM_GENERATION] = gs.memory_limit;
    svc_render_pool *rp = svc__render_pool(s);
    uint64_t threads = (uint64_t)svc_render_pool_available(rp);
    m->used[SVC_MEM_RENDER] = svc_render_pool_target_bytes(rp);
    /* the largest render of the largest scene, on every thread at once */
    uint64_t cells = (uint64_t)UG_MAX_GRID * UG_MAX_GRID, inst = (uint64_t)UG_MAX_INSTANCES * UG_KIND_COUNT;
    m->limit[SVC_MEM_RENDER] = threads * svc_render_bytes(svc_max_render_pixels(s), cells, inst);
    if (http) {
        m->used[SVC_MEM_CONNECTIONS] = http->connections * http->connection_bytes;
        m->limit[SVC_MEM_CONNECTIONS] = http->max_connections * http->connection_bytes;
        m->used[SVC_MEM_UPLOADS] = http->upload_bytes;
        m->limit[SVC_MEM_UPLOADS] = http->upload_limit;
    }
    svc__packs_memory(s, &m->used[SVC_MEM_ASSETS], &m->limit[SVC_MEM_ASSETS]);
    for (int i = 0; i < SVC_MEM_PARTS; i++)
        m->budget += m->limit[i];
}
