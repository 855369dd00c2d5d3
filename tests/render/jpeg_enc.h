/* jpeg_enc.h - test helper: JPEG files made by libjpeg's encoder in memory
 * (baseline, progressive, greyscale, CMYK, custom scan scripts), so the
 * tests need no committed pictures. */
#ifndef TEST_JPEG_ENC_H
#define TEST_JPEG_ENC_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>

typedef struct jpeg_opts {
    int quality;             /* 0 = 95 */
    int progressive;         /* jpeg_simple_progression */
    int subsample;           /* 1 = 4:2:0 (libjpeg's default), 0 = 4:4:4 */
    J_COLOR_SPACE space;     /* 0 = JCS_RGB (3 channels in); JCS_GRAYSCALE (1); JCS_CMYK (4) */
    const jpeg_scan_info *scans;
    int nscans;
} jpeg_opts;

/* Encode `px` (w x h, channels per the colour space) -> malloc'd JPEG. */
static unsigned char *jpeg_encode(const unsigned char *px, int w, int h, const jpeg_opts *o, size_t *len)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr e;
    c.err = jpeg_std_error(&e);
    jpeg_create_compress(&c);
    unsigned char *out = NULL;
    unsigned long n = 0;
    jpeg_mem_dest(&c, &out, &n);
    J_COLOR_SPACE cs = o && o->space ? o->space : JCS_RGB;
    c.image_width = (JDIMENSION)w;
    c.image_height = (JDIMENSION)h;
    c.input_components = cs == JCS_GRAYSCALE ? 1 : cs == JCS_CMYK ? 4 : 3;
    c.in_color_space = cs;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, o && o->quality ? o->quality : 95, TRUE);
    if (o && !o->subsample && cs == JCS_RGB)
        for (int i = 0; i < c.num_components; i++) c.comp_info[i].h_samp_factor = c.comp_info[i].v_samp_factor = 1;
    if (o && o->progressive) jpeg_simple_progression(&c);
    if (o && o->scans) {
        c.scan_info = o->scans;
        c.num_scans = o->nscans;
    }
    jpeg_start_compress(&c, TRUE);
    int stride = w * c.input_components;
    while (c.next_scanline < c.image_height) {
        JSAMPROW row = (JSAMPROW)(px + (size_t)c.next_scanline * (size_t)stride);
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    *len = n;
    return out;
}

#endif
