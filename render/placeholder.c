/* PLACEHOLDER until the renderer lands (rendering work). */
#include <stdio.h>
#include "ur.h"
ur_assets *ur_assets_create(const ur_assets_desc *desc, char *err)
{ (void)desc; snprintf(err, 256, "assets: not built yet"); return NULL; }
void ur_assets_destroy(ur_assets *a) { (void)a; }
size_t ur_assets_count(const ur_assets *a) { (void)a; return 0; }
const char *ur_assets_path(const ur_assets *a, size_t i) { (void)a; (void)i; return NULL; }
int ur_assets_file(const ur_assets *a, const char *path, const uint8_t **data, size_t *len,
                   const char **content_type)
{ (void)a; (void)path; (void)data; (void)len; (void)content_type; return -1; }
void ur_camera_reference(ur_camera *c, float t) { (void)c; (void)t; }
