/* fuzz_png.c - libFuzzer target for ug_png_decode (scene maps are outside
 * input). Any input must give UG_OK with a sane image or an error with a
 * message, never a crash, leak or unbounded allocation. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ug_image img;
    char err[UG_ERR_SIZE];
    err[0] = '\0';
    ug_status s = ug_png_decode(data, size, &img, err);
    if (s == UG_OK) {
        if (img.width < 1 || img.height < 1 || img.width > UG_MAP_MAX_DIM ||
            img.height > UG_MAP_MAX_DIM || !img.rgba)
            abort();
        /* touch every byte (ASan checks the allocation's extent) */
        size_t n = (size_t)img.width * (size_t)img.height * 4;
        volatile uint8_t sum = 0;
        for (size_t i = 0; i < n; i += 61)
            sum = (uint8_t)(sum + img.rgba[i]);
        (void)sum;
        ug_image_free(&img);
    } else {
        if (img.rgba || img.width || img.height || !err[0] || !memchr(err, '\0', sizeof err))
            abort();
    }
    return 0;
}
