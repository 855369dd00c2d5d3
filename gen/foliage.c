/* foliage.c - chunked, seeded scattering of instances (foliage.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmath.h"
#include "foliage.h"
#include "rng.h"
#include "terrain.h"

float ug_foliage_density(const ug_foliage_recipe *fr, const ug_octaves *density, const ug_image *map,
                         const float extent[2], float x, float y)
{
    float d = fr->density * (0.5f * ug_noise_perlin_fbm(density, x, y) + 0.5f);
    if (fr->channel != UG_CH_NONE) {
        float c = ug_map_sample(map, fr->channel, extent, x, y);
        d = d * (fr->channel_gain * (c * c) + fr->channel_bias);
    }
    return d;
}

void ug_foliage_matrix(float m[16], float x, float y, float z, float yaw_turns, float s, float stretch)
{
    float sn, cs;
    ug_sincos_turns(yaw_turns, &sn, &cs);
    m[0] = cs * s;  m[1] = sn * s; m[2] = 0.0f;  m[3] = 0.0f;
    m[4] = -sn * s; m[5] = cs * s; m[6] = 0.0f;  m[7] = 0.0f;
    m[8] = 0.0f;    m[9] = 0.0f;   m[10] = s * stretch; m[11] = 0.0f;
    m[12] = x;      m[13] = y;     m[14] = z;    m[15] = 1.0f;
}

ug_status ug_foliage_begin(ug_foliage_job *j, ug_kind kind, const ug_foliage_recipe *fr, uint32_t seed,
                           const ug_image *map, const float extent[2], const float *hm, int w, int h,
                           char *err)
{
    char name[64];
    memset(j, 0, sizeof *j);
    j->fr = fr;
    j->name = ug_kind_name(kind);
    snprintf(name, sizeof name, "foliage.%s", j->name);
    j->kseed = ug_subseed(seed, name);
    ug_octaves_init(&j->density, &fr->noise, ug_subseed(j->kseed, "density"));
    j->map = map;
    j->extent[0] = extent[0];
    j->extent[1] = extent[1];
    j->hm = hm;
    j->w = w;
    j->h = h;
    j->cx = fr->chunks[0];
    j->cy = fr->chunks[1];
    j->nchunks = j->cx * j->cy;
    j->x0 = fr->bounds[0];
    j->y0 = fr->bounds[1];
    j->cw = (fr->bounds[2] - fr->bounds[0]) / (float)j->cx;
    j->ch = (fr->bounds[3] - fr->bounds[1]) / (float)j->cy;
    j->area = j->cw * j->ch;
    j->counts = malloc((size_t)j->nchunks * sizeof *j->counts);
    j->raw_start = malloc(((size_t)j->nchunks + 1) * sizeof *j->raw_start);
    j->out_start = malloc(((size_t)j->nchunks + 1) * sizeof *j->out_start);
    j->xs = malloc((size_t)j->cx * sizeof *j->xs);
    int plan_ok = 0;
    if (j->xs) {
        for (int ci = 0; ci < j->cx; ci++)
            j->xs[ci] = j->x0 + ((float)ci + 0.5f) * j->cw; /* chunk centres */
        if ((j->axc = malloc((size_t)j->cx * sizeof *j->axc)) != NULL)
            for (int ci = 0; ci < j->cx; ci++)
                ug_map_axis_x(map, extent[0], j->xs[ci], &j->axc[ci]);
        plan_ok = ug_noise_plan_init(&j->plan, &j->density, j->xs, j->cx) == 0;
    }
    if (!j->counts || !j->raw_start || !j->out_start || !plan_ok || !j->axc) {
        ug_foliage_end(j);
        ug_errf(err, "foliage: out of memory for the chunk tables");
        return UG_ERR_NOMEM;
    }
    return UG_OK;
}

void ug_foliage_count(ug_foliage_job *j, int worker, int nworkers)
{
    float *lat = malloc(2 * (size_t)j->plan.lat_need * sizeof *lat), *nz = malloc((size_t)j->cx * sizeof *nz);
    if (!lat || !nz) {
        free(lat);
        free(nz);
        j->failed[worker] = 1;
        return;
    }
    const ug_foliage_recipe *fr = j->fr;
    for (int cj = worker; cj < j->cy; cj += nworkers) {
        float y = j->y0 + ((float)cj + 0.5f) * j->ch;
        ug_noise_perlin_plan_row(&j->plan, y, nz, lat);
        ug_map_axis ay;
        ug_map_axis_y(j->map, j->extent[1], y, &ay);
        for (int ci = 0; ci < j->cx; ci++) {
            int c = cj * j->cx + ci;
            /* = ug_foliage_density(..., xs[ci], y), bit for bit */
            float d = fr->density * (0.5f * nz[ci] + 0.5f);
            if (fr->channel != UG_CH_NONE) {
                float ch = ug_map_value(j->map, fr->channel, &j->axc[ci], &ay); /* = ug_map_sample */
                d = d * (fr->channel_gain * (ch * ch) + fr->channel_bias);
            }
            float e = d * j->area;
            ug_rng rng;
            ug_rng_seed2(&rng, j->kseed, (uint32_t)c);
            float t = e + ug_rng_float(&rng);
            /* t >= 0; saturate so the sum detects overflow without UB */
            j->counts[c] = t < (float)UG_FOLIAGE_MAX_CANDIDATES ? (int32_t)t : UG_FOLIAGE_MAX_CANDIDATES;
        }
    }
    free(lat);
    free(nz);
}

ug_status ug_foliage_plan(ug_foliage_job *j, char *err)
{
    for (int t = 0; t < UG_FOLIAGE_MAX_WORKERS; t++)
        if (j->failed[t]) {
            ug_errf(err, "foliage: out of memory for the density rows");
            return UG_ERR_NOMEM;
        }
    int64_t raw = 0;
    for (int c = 0; c < j->nchunks; c++) {
        j->raw_start[c] = (int32_t)(raw < UG_FOLIAGE_MAX_CANDIDATES ? raw : UG_FOLIAGE_MAX_CANDIDATES);
        raw += j->counts[c];
    }
    int limit = j->fr->limit;
    int64_t cap = limit > 0 ? UG_FOLIAGE_MAX_CANDIDATES : UG_MAX_INSTANCES;
    if (raw > cap) {
        ug_errf(err, "foliage.%s: %s%lld instances (density %g over the bounds) exceed the limit of %lld "
                "per kind; lower foliage.%s.density%s",
                j->name, raw >= UG_FOLIAGE_MAX_CANDIDATES ? "at least " : "", (long long)raw,
                (double)j->fr->density, (long long)cap, j->name,
                limit > 0 ? "" : " or set foliage.<kind>.limit");
        return UG_ERR_LIMIT;
    }
    j->raw_start[j->nchunks] = (int32_t)raw;
    if (limit > 0 && raw > limit) {
        if (limit > UG_MAX_INSTANCES) {
            ug_errf(err, "foliage.%s.limit: %d exceeds %d", j->name, limit,
                    UG_MAX_INSTANCES);
            return UG_ERR_LIMIT;
        }
        int32_t *idx = malloc((size_t)raw * sizeof *idx);
        j->keep = calloc((size_t)raw, 1);
        if (!idx || !j->keep) {
            free(idx);
            ug_errf(err, "foliage: out of memory for the limit selection");
            return UG_ERR_NOMEM;
        }
        for (int32_t i = 0; i < (int32_t)raw; i++)
            idx[i] = i;
        ug_rng rng;
        ug_rng_seed2(&rng, ug_subseed(j->kseed, "limit"), 0);
        for (int t = 0; t < limit; t++) { /* partial Fisher-Yates */
            uint32_t r = (uint32_t)t + ug_rng_below(&rng, (uint32_t)(raw - t));
            int32_t tmp = idx[t];
            idx[t] = idx[r];
            idx[r] = tmp;
        }
        for (int t = 0; t < limit; t++)
            j->keep[idx[t]] = 1;
        free(idx);
        int32_t out = 0;
        for (int c = 0; c < j->nchunks; c++) {
            j->out_start[c] = out;
            for (int32_t g = j->raw_start[c]; g < j->raw_start[c + 1]; g++)
                out += j->keep[g];
        }
        j->out_start[j->nchunks] = out;
        j->total = out;
    } else {
        memcpy(j->out_start, j->raw_start, ((size_t)j->nchunks + 1) * sizeof *j->out_start);
        j->total = (int)raw;
    }
    j->out = malloc((size_t)(j->total > 0 ? j->total : 1) * 16 * sizeof(float));
    if (!j->out) {
        ug_errf(err, "foliage: out of memory for the instances");
        return UG_ERR_NOMEM;
    }
    return UG_OK;
}

void ug_foliage_emit(ug_foliage_job *j, int worker, int nworkers)
{
    const ug_foliage_recipe *fr = j->fr;
    for (int cj = worker; cj < j->cy; cj += nworkers) {
        float cy0 = j->y0 + (float)cj * j->ch;
        for (int ci = 0; ci < j->cx; ci++) {
            int c = cj * j->cx + ci;
            int n = j->counts[c];
            if (n == 0)
                continue;
            float cx0 = j->x0 + (float)ci * j->cw;
            ug_rng rng;
            ug_rng_seed2(&rng, j->kseed, (uint32_t)c);
            (void)ug_rng_u32(&rng); /* the count's U */
            int32_t o = j->out_start[c], g = j->raw_start[c];
            for (int p = 0; p < n; p++, g++) {
                float x = cx0 + ug_rng_float(&rng) * j->cw;
                float y = cy0 + ug_rng_float(&rng) * j->ch;
                float yaw = ug_rng_float(&rng);
                float s = ug_rng_range(&rng, fr->scale[0], fr->scale[1]);
                float z = ug_rng_range(&rng, fr->stretch[0], fr->stretch[1]);
                if (j->keep && !j->keep[g])
                    continue;
                float gz = ug_ground_height(j->hm, j->w, j->h, j->extent, x, y);
                ug_foliage_matrix(j->out + (size_t)o * 16, x, y, gz, yaw, s, z);
                o++;
            }
        }
    }
}

void ug_foliage_end(ug_foliage_job *j)
{
    ug_noise_plan_free(&j->plan);
    free(j->xs);
    free(j->axc);
    j->xs = NULL;
    j->axc = NULL;
    free(j->counts);
    free(j->raw_start);
    free(j->out_start);
    free(j->keep);
    j->counts = j->raw_start = j->out_start = NULL;
    j->keep = NULL;
}
