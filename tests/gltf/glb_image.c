/* glb_image.c - for the GLB tests (test_export.mjs): one image of a GLB file
 * decoded by the project's decoders (render/ur_image.h: PNG or JPEG by its
 * bytes, libjpeg-turbo for the JPEG) and written out as an RGBA PNG, which
 * the node tests read with pngjs (node has no JPEG decoder).
 *
 *   glb_image FILE.glb NAME OUT.png
 *
 * Prints "<mimeType> <bytes> <width>x<height>" of the image. Exit 0, or 1
 * with a message (no such image, not a GLB, an image that does not decode
 * or whose bytes are not its mimeType). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"
#include "ur_image.h"

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static int fail(const char *msg, const char *arg)
{
    fprintf(stderr, "glb_image: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 4) return fail("usage: glb_image FILE.glb NAME OUT.png", NULL);
    FILE *f = fopen(argv[1], "rb");
    if (!f) return fail("cannot open", argv[1]);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (n < 28 || n > (1L << 30)) {
        fclose(f);
        return fail("not a GLB of a usable size", argv[1]);
    }
    uint8_t *b = malloc((size_t)n);
    size_t got = b ? fread(b, 1, (size_t)n, f) : 0;
    fclose(f);
    if (got != (size_t)n) return fail("cannot read", argv[1]);
    size_t jl = le32(b + 12);
    if (le32(b) != 0x46546C67u || le32(b + 8) != (uint32_t)n || 20 + jl + 8 > (size_t)n) return fail("not a GLB", argv[1]);
    const uint8_t *bin = b + 20 + jl + 8;
    size_t bin_len = le32(b + 20 + jl);
    cJSON *j = cJSON_ParseWithLength((const char *)b + 20, jl);
    const cJSON *im = NULL, *it;
    cJSON_ArrayForEach(it, cJSON_GetObjectItemCaseSensitive(j, "images"))
    {
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(it, "name");
        if (cJSON_IsString(nm) && !strcmp(nm->valuestring, argv[2])) im = it;
    }
    if (!im) return fail("no image named", argv[2]);
    const cJSON *mime = cJSON_GetObjectItemCaseSensitive(im, "mimeType");
    int vi = cJSON_GetObjectItemCaseSensitive(im, "bufferView") ? cJSON_GetObjectItemCaseSensitive(im, "bufferView")->valueint : -1;
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(j, "bufferViews"), vi);
    const cJSON *vo = cJSON_GetObjectItemCaseSensitive(v, "byteOffset"), *vl = cJSON_GetObjectItemCaseSensitive(v, "byteLength");
    size_t off = vo ? (size_t)vo->valuedouble : 0, len = vl ? (size_t)vl->valuedouble : 0;
    if (!v || !cJSON_IsString(mime) || off + len > bin_len) return fail("the image's bufferView is not in the BIN chunk", argv[2]);
    ur_image_format fmt = ur_image_sniff(bin + off, len);
    const char *type = ur_image_content_type(fmt);
    if (!type || strcmp(type, mime->valuestring)) return fail("the image's bytes are not its mimeType", mime->valuestring);
    char err[UG_ERR_SIZE] = "";
    ug_image img;
    memset(&img, 0, sizeof img);
    if (ur_image_decode(bin + off, len, &img, err) != UG_OK) return fail("does not decode", err);
    uint8_t *png = NULL;
    size_t png_len = 0;
    if (ug_png_encode_rgba8(img.rgba, img.width, img.height, img.width * 4, 1, -1, &png, &png_len, err) != UG_OK)
        return fail("cannot encode the PNG", err);
    FILE *o = fopen(argv[3], "wb");
    if (!o || fwrite(png, 1, png_len, o) != png_len || fclose(o) != 0) return fail("cannot write", argv[3]);
    printf("%s %zu %dx%d\n", mime->valuestring, len, img.width, img.height);
    free(png);
    ug_image_free(&img);
    cJSON_Delete(j);
    free(b);
    return 0;
}
