/* ur_lod.c - terrain level of detail, see ur_lod.h. */
#include "ur_lod.h"

static float vertex_pos(int a, int texels, float extent)
{
    if (a <= 0) return 0.0f;
    if (a >= texels + 1) return extent;
    return ((float)a - 0.5f) * (extent / (float)texels);
}

int ur_lod_lines(int texels, float extent, float eye, float focal_px, float max_px, uint32_t *lines)
{
    int last = texels + 1, n = 0, a = 0;
    lines[n++] = 0;
    while (a < last) {
        int s = UR_LOD_MAX_STEP;
        while (s > 1 && a % s != 0) s >>= 1;
        for (; s > 1; s >>= 1) {
            int b = a + s < last ? a + s : last;
            float lo = vertex_pos(a, texels, extent), hi = vertex_pos(b, texels, extent);
            float d = eye < lo ? lo - eye : (eye > hi ? eye - hi : 0.0f);
            if ((hi - lo) * focal_px <= max_px * d) break;
        }
        a = a + s < last ? a + s : last;
        lines[n++] = (uint32_t)a;
    }
    return n;
}

/* Flagged grid cells a in [a0, a1), b in [b0, b1): four prefix-sum terms. */
static uint32_t flagged(const uint32_t *sum, size_t sw, uint32_t a0, uint32_t a1, uint32_t b0, uint32_t b1)
{
    return sum[(size_t)b1 * sw + a1] - sum[(size_t)b0 * sw + a1] - sum[(size_t)b1 * sw + a0] + sum[(size_t)b0 * sw + a0];
}

/* The tensor grid's cells, two triangles each; with `sum`, only the cells
 * holding at least one flagged grid cell. */
static size_t cells(const uint32_t *xl, int nx, const uint32_t *yl, int ny, int w, const uint32_t *sum,
                    uint32_t *idx)
{
    uint32_t vw = (uint32_t)w + 2;
    size_t sw = (size_t)w + 2, o = 0;
    for (int j = 0; j + 1 < ny; j++)
        for (int i = 0; i + 1 < nx; i++) {
            if (sum && !flagged(sum, sw, xl[i], xl[i + 1], yl[j], yl[j + 1])) continue;
            uint32_t v00 = yl[j] * vw + xl[i], v10 = yl[j] * vw + xl[i + 1];
            uint32_t v01 = yl[j + 1] * vw + xl[i], v11 = yl[j + 1] * vw + xl[i + 1];
            idx[o++] = v00; idx[o++] = v10; idx[o++] = v11;
            idx[o++] = v00; idx[o++] = v11; idx[o++] = v01;
        }
    return o;
}

size_t ur_lod_ground(const uint32_t *xl, int nx, const uint32_t *yl, int ny, int w, uint32_t *idx)
{
    return cells(xl, nx, yl, ny, w, NULL, idx);
}

void ur_lod_cell_sums(const uint8_t *cell_flag, int w, int h, uint32_t *sum)
{
    size_t cw = (size_t)w + 1, sw = (size_t)w + 2;
    for (size_t a = 0; a < sw; a++) sum[a] = 0;
    for (size_t b = 1; b <= (size_t)h + 1; b++) {
        uint32_t row = 0;
        sum[b * sw] = 0;
        for (size_t a = 1; a <= cw; a++) {
            row += cell_flag[(b - 1) * cw + (a - 1)] ? 1u : 0u;
            sum[b * sw + a] = sum[(b - 1) * sw + a] + row;
        }
    }
}

size_t ur_lod_leaf(const uint32_t *xl, int nx, const uint32_t *yl, int ny, int w, const uint32_t *sum,
                   uint32_t *idx)
{
    return cells(xl, nx, yl, ny, w, sum, idx);
}
