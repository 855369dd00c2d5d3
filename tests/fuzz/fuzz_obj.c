/* fuzz_obj.c - libFuzzer target for ur_obj_parse (OBJ models, which the
 * viewer may fetch from a server). Properties: no crash, leak, overflow or
 * undefined behaviour; a rejected model has a message and an empty mesh; an
 * accepted one has 1..UR_MESH_MAX_VERTICES vertices, a whole number of
 * triangles, every index below vertex_count, and every vertex used; and
 * every index of an accepted `f` line, read independently with strtoll, is
 * within 1..(number of v / vt / vn lines before it), so an index that does
 * not fit an int cannot alias a valid one. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ur_models.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The faces of an accepted model, re-read: each of the 9 indices of an `f`
 * line (sscanf "%d/%d/%d %d/%d/%d %d/%d/%d" syntax) must be in range. */
static void check_faces(const char *text, size_t len)
{
    long long nv = 0, nt = 0, nn = 0;
    char buf[256];
    for (size_t i = 0; i < len;) {
        size_t j = i;
        while (j < len && text[j] != '\n') j++;
        size_t l = j - i;
        if (l >= sizeof buf)
            abort();  /* the parser rejects long lines */
        memcpy(buf, text + i, l);
        buf[l] = 0;
        i = j + 1;
        if (!strncmp(buf, "v ", 2)) {
            nv++;
        } else if (!strncmp(buf, "vt ", 3)) {
            nt++;
        } else if (!strncmp(buf, "vn ", 3)) {
            nn++;
        } else if (!strncmp(buf, "f ", 2)) {
            const char *p = buf + 2;
            for (int k = 0; k < 9; k++) {
                char *end;
                long long v = strtoll(p, &end, 10);
                if (end == p)
                    abort();  /* the parser rejects a missing number */
                long long max = k % 3 == 0 ? nv : k % 3 == 1 ? nt : nn;
                if (v < 1 || v > max)
                    abort();
                p = end;
                if (k % 3 != 2 && *p++ != '/')
                    abort();
            }
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ur_mesh m;
    char err[128];
    err[0] = '\0';
    memset(&m, 0x55, sizeof m);
    if (ur_obj_parse((const char *)data, size, &m, err, sizeof err) != 0) {
        if (!err[0] || !memchr(err, 0, sizeof err) || m.data || m.indices || m.vertex_count ||
            m.index_count)
            abort();
        return 0;
    }
    if (m.vertex_count < 1 || m.vertex_count > UR_MESH_MAX_VERTICES || m.index_count < 3 ||
        m.index_count % 3 || !m.data || !m.indices)
        abort();
    check_faces((const char *)data, size);
    unsigned char *used = calloc((size_t)m.vertex_count, 1);
    if (!used)
        abort();
    for (int i = 0; i < m.index_count; i++) {
        if (m.indices[i] >= (uint32_t)m.vertex_count)
            abort();
        used[m.indices[i]] = 1;
    }
    volatile float sum = 0.0f;
    for (int v = 0; v < m.vertex_count; v++) {
        if (!used[v])
            abort();
        sum += m.data[v * 8 + 7];  /* the last float of each vertex: ASan checks the extent */
    }
    (void)sum;
    free(used);
    ur_mesh_free(&m);
    if (m.data || m.indices || m.vertex_count || m.index_count)
        abort();
    return 0;
}
