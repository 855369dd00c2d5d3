/*
 * ur_jpeg.c - JPEG textures through libjpeg-turbo's libjpeg API (ur_image.h).
 *
 * Defensive in the way gen/png.c is: the file size is checked first, the
 * frame header (read by jpeg_read_header, which allocates only small fixed
 * tables) gives the size and the component count, which are checked before
 * jpeg_start_decompress allocates anything sized by the image; libjpeg's
 * working memory is capped (mem->max_memory_to_use), a progress monitor
 * stops files with more than UR_JPEG_MAX_SCANS scans, and every libjpeg
 * warning is an error (libjpeg would otherwise "recover" from truncation or
 * corrupt data by filling the image with grey). Errors longjmp back into
 * decode(); all state that changes after setjmp lives in a heap struct.
 */
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <jerror.h>

#include "ur_image.h"

#ifndef JCS_EXTENSIONS
#error "ur_jpeg.c needs libjpeg-turbo (JCS_EXT_RGBA)"
#endif

typedef struct jpeg_state {
    struct jpeg_decompress_struct cinfo;
    struct jpeg_error_mgr jerr;
    struct jpeg_progress_mgr progress;
    jmp_buf jmp;
    ug_status status;           /* of the failure that longjmp'd */
    char msg[JMSG_LENGTH_MAX + 64];
    uint8_t *pixels;            /* output, owned until handed over */
} jpeg_state;

static jpeg_state *state_of(j_common_ptr c)
{
    /* cinfo is the first member */
    return (jpeg_state *)(void *)c;
}

static void fail(j_common_ptr c, ug_status st)
{
    jpeg_state *s = state_of(c);
    char m[JMSG_LENGTH_MAX];
    (*c->err->format_message)(c, m);
    s->status = st;
    int code = c->err->msg_code;
    if (code == JERR_OUT_OF_MEMORY || code == JERR_NO_BACKING_STORE)
        snprintf(s->msg, sizeof s->msg, "the decoder needs more than %u MiB (%s)",
                 (unsigned)(UR_JPEG_MAX_MEMORY >> 20), m);
    else if (code == JWRN_JPEG_EOF || code == JERR_INPUT_EOF)
        snprintf(s->msg, sizeof s->msg, "file is truncated (%s)", m);
    else
        snprintf(s->msg, sizeof s->msg, "%s", m);
    longjmp(s->jmp, 1);
}

static void on_error(j_common_ptr c)
{
    int code = c->err->msg_code;
    fail(c, code == JERR_OUT_OF_MEMORY || code == JERR_NO_BACKING_STORE ? UG_ERR_LIMIT : UG_ERR_CORRUPT);
}

/* level -1: a warning (corrupt data libjpeg would paper over): fatal.
 * Levels >= 0 are trace messages: ignored. */
static void on_message(j_common_ptr c, int level)
{
    if (level < 0) fail(c, UG_ERR_CORRUPT);
}

static void on_progress(j_common_ptr c)
{
    jpeg_state *s = state_of(c);
    if (s->cinfo.input_scan_number > UR_JPEG_MAX_SCANS) {
        s->status = UG_ERR_LIMIT;
        snprintf(s->msg, sizeof s->msg, "more than %d scans", UR_JPEG_MAX_SCANS);
        longjmp(s->jmp, 1);
    }
}

static void jpeg_fail(char *err, ug_status *st, ug_status code, const char *msg)
{
    *st = code;
    ug_errf(err, "jpeg: %s", msg);
}

/* The libjpeg part. Returns UG_OK with s->pixels, or a status with s->msg. */
static ug_status decode(jpeg_state *s, const uint8_t *data, size_t len, int *w, int *h)
{
    struct jpeg_decompress_struct *ci = &s->cinfo;
    ci->err = jpeg_std_error(&s->jerr);
    s->jerr.error_exit = on_error;
    s->jerr.emit_message = on_message;
    if (setjmp(s->jmp)) {
        jpeg_destroy_decompress(ci);
        free(s->pixels);
        s->pixels = NULL;
        return s->status;
    }
    jpeg_create_decompress(ci);
    ci->mem->max_memory_to_use = UR_JPEG_MAX_MEMORY;
    s->progress.progress_monitor = on_progress;
    ci->progress = &s->progress;
    jpeg_mem_src(ci, data, (unsigned long)len);
    /* COM and APPn markers (EXIF, ICC profiles, ...) are skipped unread:
     * libjpeg's default; nothing of them is kept */
    (void)jpeg_read_header(ci, TRUE);      /* errors longjmp; TRUE: an image must follow */

    JDIMENSION iw = ci->image_width, ih = ci->image_height;
    if (iw == 0 || ih == 0) {
        s->status = UG_ERR_CORRUPT;
        snprintf(s->msg, sizeof s->msg, "image has zero width or height");
        longjmp(s->jmp, 1);
    }
    if (iw > UR_IMAGE_MAX_DIM || ih > UR_IMAGE_MAX_DIM || (uint64_t)iw * ih > UR_IMAGE_MAX_PIXELS) {
        s->status = UG_ERR_LIMIT;
        snprintf(s->msg, sizeof s->msg, "image is %ux%u, the limit is %dx%d pixels", (unsigned)iw,
                 (unsigned)ih, UR_IMAGE_MAX_DIM, UR_IMAGE_MAX_DIM);
        longjmp(s->jmp, 1);
    }
    J_COLOR_SPACE cs = ci->jpeg_color_space;
    if (cs == JCS_CMYK || cs == JCS_YCCK) {
        s->status = UG_ERR_FORMAT;
        snprintf(s->msg, sizeof s->msg, "CMYK JPEGs are not supported (save the texture as RGB)");
        longjmp(s->jmp, 1);
    }
    if (!((ci->num_components == 1 && cs == JCS_GRAYSCALE) ||
          (ci->num_components == 3 && (cs == JCS_YCbCr || cs == JCS_RGB)))) {
        s->status = UG_ERR_FORMAT;
        snprintf(s->msg, sizeof s->msg, "%d components in colour space %d: only greyscale and RGB JPEGs are supported",
                 ci->num_components, (int)cs);
        longjmp(s->jmp, 1);
    }
    if (ci->data_precision != 8) {
        s->status = UG_ERR_FORMAT;
        snprintf(s->msg, sizeof s->msg, "%d-bit samples: only 8-bit JPEGs are supported", ci->data_precision);
        longjmp(s->jmp, 1);
    }
    ci->out_color_space = JCS_EXT_RGBA;
    ci->dct_method = JDCT_ISLOW;      /* the accurate integer IDCT (the default, stated) */
    ci->do_fancy_upsampling = TRUE;
    jpeg_start_decompress(ci);
    if (ci->output_width != iw || ci->output_height != ih || ci->output_components != 4) {
        s->status = UG_ERR_CORRUPT;
        snprintf(s->msg, sizeof s->msg, "unexpected output layout");
        longjmp(s->jmp, 1);
    }
    size_t row = (size_t)iw * 4;
    s->pixels = malloc(row * ih);
    if (!s->pixels) {
        s->status = UG_ERR_NOMEM;
        snprintf(s->msg, sizeof s->msg, "out of memory for %ux%u pixels", (unsigned)iw, (unsigned)ih);
        longjmp(s->jmp, 1);
    }
    while (ci->output_scanline < ih) {
        JSAMPROW r = s->pixels + row * ci->output_scanline;
        if (jpeg_read_scanlines(ci, &r, 1) != 1) {
            s->status = UG_ERR_CORRUPT;
            snprintf(s->msg, sizeof s->msg, "file is truncated");
            longjmp(s->jmp, 1);
        }
    }
    (void)jpeg_finish_decompress(ci);  /* reads up to EOI: truncation is a warning, hence an error */
    jpeg_destroy_decompress(ci);
    *w = (int)iw;
    *h = (int)ih;
    return UG_OK;
}

ug_status ur_jpeg_decode(const void *data, size_t len, ug_image *out, char *err)
{
    ug_status st = UG_OK;
    if (!out) {
        jpeg_fail(err, &st, UG_ERR_INVALID, "no output image");
        return st;
    }
    memset(out, 0, sizeof *out);
    if (!data && len) {
        jpeg_fail(err, &st, UG_ERR_INVALID, "no input");
        return st;
    }
    if (len > UR_IMAGE_MAX_BYTES) {
        ug_errf(err, "jpeg: file is %zu bytes, the limit is %u bytes", len,
                (unsigned)UR_IMAGE_MAX_BYTES);
        return UG_ERR_LIMIT;
    }
    if (ur_image_sniff(data, len) != UR_IMAGE_JPEG) {
        jpeg_fail(err, &st, UG_ERR_FORMAT, "not a JPEG file (no FF D8 FF start of image)");
        return st;
    }
    jpeg_state *s = calloc(1, sizeof *s);
    if (!s) {
        jpeg_fail(err, &st, UG_ERR_NOMEM, "out of memory");
        return st;
    }
    int w = 0, h = 0;
    st = decode(s, data, len, &w, &h);
    if (st != UG_OK) {
        ug_errf(err, "jpeg: %.240s", s->msg[0] ? s->msg : "cannot decode");
        free(s);
        return st;
    }
    out->width = w;
    out->height = h;
    out->rgba = s->pixels;
    free(s);
    return UG_OK;
}
