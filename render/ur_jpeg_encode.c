/*
 * ur_jpeg_encode.c - JPEG encoding through libjpeg-turbo's libjpeg API
 * (ur_jpeg_encode.h).
 *
 * The input rows go in as JCS_EXT_RGBX (libjpeg-turbo reads the 4-byte
 * pixels and skips the fourth byte: no conversion pass of our own), all row
 * pointers at once. The output goes to libjpeg's memory destination, whose
 * buffer libjpeg allocates with malloc and grows; it is ours once the
 * compression finishes (freed here on failure). libjpeg reports errors by
 * calling error_exit, which longjmps back here; everything that changes
 * after setjmp lives in a heap struct.
 */
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>

#include "ur_jpeg_encode.h"

#ifndef JCS_EXTENSIONS
#error "ur_jpeg_encode.c needs libjpeg-turbo (JCS_EXT_RGBX)"
#endif

typedef struct enc_state {
    struct jpeg_compress_struct cinfo;   /* first: the error handler finds the state from it */
    struct jpeg_error_mgr jerr;
    jmp_buf jmp;
    char msg[JMSG_LENGTH_MAX];
    unsigned char *out;                  /* libjpeg's memory destination */
    unsigned long out_len;
    JSAMPROW *rows;
} enc_state;

static void on_error(j_common_ptr c)
{
    enc_state *s = (enc_state *)(void *)c;
    (*c->err->format_message)(c, s->msg);
    longjmp(s->jmp, 1);
}

static void on_message(j_common_ptr c, int level)
{
    (void)c;
    (void)level;   /* the compressor's warnings (none for valid settings) are not printed */
}

ug_status ur_jpeg_encode_rgbx(const uint8_t *rgbx, int width, int height, size_t stride, int quality,
                              uint8_t **jpeg, size_t *len, char *err)
{
    if (jpeg) *jpeg = NULL;
    if (len) *len = 0;
    if (!rgbx || !jpeg || !len) {
        ug_errf(err, "jpeg: no pixels or output");
        return UG_ERR_INVALID;
    }
    if (width < 1 || height < 1 || width > UR_JPEG_ENCODE_MAX_DIM || height > UR_JPEG_ENCODE_MAX_DIM) {
        ug_errf(err, "jpeg: size %dx%d outside 1..%d", width, height, UR_JPEG_ENCODE_MAX_DIM);
        return UG_ERR_INVALID;
    }
    if (stride < (size_t)width * 4) {
        ug_errf(err, "jpeg: row stride %zu below 4 x width %d", stride, width);
        return UG_ERR_INVALID;
    }
    if (quality < 1 || quality > 100) {
        ug_errf(err, "jpeg: quality %d outside 1..100", quality);
        return UG_ERR_INVALID;
    }
    enc_state *s = calloc(1, sizeof *s);
    JSAMPROW *rows = malloc((size_t)height * sizeof *rows);
    if (!s || !rows) {
        free(s);
        free(rows);
        ug_errf(err, "jpeg: out of memory");
        return UG_ERR_NOMEM;
    }
    s->rows = rows;
    for (int y = 0; y < height; y++) rows[y] = (JSAMPROW)(uintptr_t)(rgbx + (size_t)y * stride);
    struct jpeg_compress_struct *c = &s->cinfo;
    c->err = jpeg_std_error(&s->jerr);
    s->jerr.error_exit = on_error;
    s->jerr.emit_message = on_message;
    if (setjmp(s->jmp)) {
        jpeg_destroy_compress(c);
        ug_errf(err, "jpeg: %s", s->msg);
        free(s->out);
        free(s->rows);
        int nomem = strstr(s->msg, "memory") != NULL;
        free(s);
        return nomem ? UG_ERR_NOMEM : UG_ERR_INVALID;
    }
    jpeg_create_compress(c);
    jpeg_mem_dest(c, &s->out, &s->out_len);
    c->image_width = (JDIMENSION)width;
    c->image_height = (JDIMENSION)height;
    c->input_components = 4;
    c->in_color_space = JCS_EXT_RGBX;
    jpeg_set_defaults(c);   /* YCbCr, 4:2:0, JFIF 1.01 density 1:1, no smoothing, no restarts */
    jpeg_set_quality(c, quality, TRUE);
    c->dct_method = JDCT_ISLOW;
    c->optimize_coding = TRUE;
    c->smoothing_factor = 0;
    c->restart_interval = 0;
    c->restart_in_rows = 0;
    c->comp_info[0].h_samp_factor = 2;
    c->comp_info[0].v_samp_factor = 2;
    c->comp_info[1].h_samp_factor = c->comp_info[1].v_samp_factor = 1;
    c->comp_info[2].h_samp_factor = c->comp_info[2].v_samp_factor = 1;
    jpeg_start_compress(c, TRUE);
    while (c->next_scanline < c->image_height)
        jpeg_write_scanlines(c, rows + c->next_scanline, c->image_height - c->next_scanline);
    jpeg_finish_compress(c);
    jpeg_destroy_compress(c);
    *jpeg = s->out;
    *len = (size_t)s->out_len;
    free(s->rows);
    free(s);
    return UG_OK;
}
