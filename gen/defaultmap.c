/* defaultmap.c - the default scene map (assets/default-map.png, made by
 * tools/mkmap.c; docs/default-map.md), embedded into the library at build
 * time by cmake/Embed.cmake (bin2c). */
#include "ug.h"

extern const unsigned char ug_embedded_default_map[];
extern const unsigned long ug_embedded_default_map_len;

const uint8_t *ug_default_map_png(size_t *len)
{
    if (len)
        *len = (size_t)ug_embedded_default_map_len;
    return ug_embedded_default_map;
}
