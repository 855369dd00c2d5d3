/* fuzz_obj.c - libFuzzer target for ur_obj_parse_ex (OBJ models: uploaded in
 * asset packs, fetched by the viewer). Properties: no crash, leak, overflow
 * or undefined behaviour; a rejected model has a message and an empty mesh;
 * an accepted one has 1..UR_MESH_MAX_VERTICES vertices, a whole number of
 * triangles (at most UR_OBJ_MAX_TRIANGLES, as the info says), every index
 * below vertex_count, every vertex used, finite data within
 * UR_OBJ_MAX_COORD, no triangle of zero area (degenerate ones are dropped);
 * the statement counts of the info match the text; every corner index of
 * every `f` line, re-read independently with strtoll, is within
 * 1..count or -count..-1 of the v / vt / vn statements before it (so an
 * index that does not fit an int cannot alias a valid one); a second parse
 * gives the same bytes; four quarter turns of ur_mesh_orient give the mesh
 * back bit for bit. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ur_models.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int ws(char c)
{
    return c == ' ' || c == '\t';
}

static void check_index(const char **p, long long count)
{
    char *end;
    long long v = strtoll(*p, &end, 10);
    if (end == *p) abort();   /* the parser rejects a missing number */
    if (v == 0 || v > count || v < -count) abort();
    *p = end;
}

/* Re-read the statements of an accepted model. */
static void check_text(const char *text, size_t len, const ur_obj_info *info)
{
    long long nv = 0, nt = 0, nn = 0, nf = 0;
    char *buf = malloc(UR_OBJ_MAX_LINE);
    if (!buf) abort();
    for (size_t i = 0; i < len;) {
        size_t j = i;
        while (j < len && text[j] != '\n') j++;
        size_t l = j - i;
        if (l >= UR_OBJ_MAX_LINE) abort();   /* the parser rejects long lines */
        memcpy(buf, text + i, l);
        buf[l] = 0;
        i = j + 1;
        const char *s = buf;
        while (ws(*s)) s++;
        if (!strncmp(s, "v", 1) && ws(s[1])) {
            nv++;
        } else if (!strncmp(s, "vt", 2) && ws(s[2])) {
            nt++;
        } else if (!strncmp(s, "vn", 2) && ws(s[2])) {
            nn++;
        } else if (!strncmp(s, "f", 1) && ws(s[1])) {
            nf++;
            const char *p = s + 1;
            int corners = 0;
            for (;;) {
                while (ws(*p)) p++;
                if (!*p || *p == '\r') break;
                check_index(&p, nv);
                if (*p == '/') {
                    p++;
                    if (*p != '/') check_index(&p, nt);
                    if (*p == '/') {
                        p++;
                        check_index(&p, nn);
                    }
                }
                corners++;
            }
            if (corners < 3 || corners > UR_OBJ_MAX_FACE_CORNERS) abort();
        }
    }
    free(buf);
    if (nv != info->positions || nt != info->texcoords || nn != info->normals || nf != info->faces) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ur_mesh m;
    ur_obj_info info;
    char err[128];
    err[0] = '\0';
    memset(&m, 0x55, sizeof m);
    if (ur_obj_parse_ex((const char *)data, size, &m, &info, err, sizeof err) != 0) {
        if (!err[0] || !memchr(err, 0, sizeof err) || m.data || m.indices || m.vertex_count || m.index_count)
            abort();
        return 0;
    }
    if (m.vertex_count < 1 || m.vertex_count > UR_MESH_MAX_VERTICES || m.index_count < 3 || m.index_count % 3 ||
        !m.data || !m.indices || info.triangles * 3 != m.index_count || info.triangles > UR_OBJ_MAX_TRIANGLES)
        abort();
    check_text((const char *)data, size, &info);
    unsigned char *used = calloc((size_t)m.vertex_count, 1);
    if (!used) abort();
    for (int i = 0; i < m.index_count; i++) {
        if (m.indices[i] >= (uint32_t)m.vertex_count) abort();
        used[m.indices[i]] = 1;
    }
    for (int v = 0; v < m.vertex_count; v++) {
        if (!used[v]) abort();
        for (int c = 0; c < 8; c++) {
            float x = m.data[v * 8 + c];
            if (!isfinite(x) || (c < 3 && fabsf(x) > UR_OBJ_MAX_COORD)) abort();
        }
    }
    free(used);
    for (int t = 0; t < m.index_count / 3; t++) {
        const float *a = m.data + (size_t)m.indices[t * 3] * 8, *b = m.data + (size_t)m.indices[t * 3 + 1] * 8,
                    *c = m.data + (size_t)m.indices[t * 3 + 2] * 8;
        double e0[3], e1[3];
        for (int k = 0; k < 3; k++) {
            e0[k] = (double)b[k] - (double)a[k];
            e1[k] = (double)c[k] - (double)a[k];
        }
        double nx = e0[1] * e1[2] - e0[2] * e1[1], ny = e0[2] * e1[0] - e0[0] * e1[2],
               nz = e0[0] * e1[1] - e0[1] * e1[0];
        if (nx == 0.0 && ny == 0.0 && nz == 0.0) abort();
    }
    /* deterministic */
    ur_mesh again;
    if (ur_obj_parse_ex((const char *)data, size, &again, NULL, err, sizeof err) != 0 ||
        again.vertex_count != m.vertex_count || again.index_count != m.index_count ||
        memcmp(again.data, m.data, (size_t)m.vertex_count * 32) ||
        memcmp(again.indices, m.indices, (size_t)m.index_count * 4))
        abort();
    /* a quarter turn four times is the identity (negations only) */
    for (int q = 0; q < 4; q++) ur_mesh_orient(&again, 1, 1.0f);
    if (memcmp(again.data, m.data, (size_t)m.vertex_count * 32)) abort();
    ur_mesh_free(&again);
    ur_mesh_free(&m);
    if (m.data || m.indices || m.vertex_count || m.index_count) abort();
    return 0;
}
