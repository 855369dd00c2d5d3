/* PLACEHOLDER until the headless renderer lands (rendering work). */
#include <stdio.h>
#include "headless.h"
srv_headless *srv_headless_create(const char *want, const ur_assets *assets, char *backend,
                                  size_t backend_size, char *err)
{
    (void)want; (void)assets;
    if (backend && backend_size) backend[0] = 0;
    snprintf(err, 256, "headless rendering: not built yet");
    return NULL;
}
void srv_headless_destroy(srv_headless *h) { (void)h; }
int srv_headless_render_png(srv_headless *h, const ug_scene *scene, const ur_camera *cam,
                            int width, int height, uint8_t **png, size_t *png_len, char *err)
{
    (void)h; (void)scene; (void)cam; (void)width; (void)height; (void)png; (void)png_len;
    snprintf(err, 256, "headless rendering: not built yet");
    return -1;
}
