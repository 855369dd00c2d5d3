/* constants_dump: the C side of the shared constants as JSON on stdout, for
 * tests/web/test_constants.mjs (the page's values must be the same): the
 * reference camera as ur_camera_reference computes it at the times given on
 * the command line, the sky, the kind names of gen (ug_kind_name), of the
 * built-in models (ur_model_name) and of pack slots (ur_pack_model_name), the
 * material table (UC_MATERIALS, as ur_renderer.c builds it: colours as the
 * float uniform) and the shader variant strings the renderer inserts.
 *   constants_dump T...  */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uc_constants.h"
#include "ug.h"
#include "ur.h"
#include "ur_models.h"
#include "ur_pack.h"

static void lower_string(const char *s)
{
    putchar('"');
    for (; *s; s++) putchar(tolower((unsigned char)*s));
    putchar('"');
}

static void string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '\n') fputs("\\n", stdout);
        else if (*s == '"' || *s == '\\') printf("\\%c", *s);
        else putchar(*s);
    }
    putchar('"');
}

static void vec3(const char *name, const float v[3])
{
    printf("\"%s\": [%.9g, %.9g, %.9g]", name, (double)v[0], (double)v[1], (double)v[2]);
}

/* one material, as ur_renderer.c's UR_MATERIAL makes it */
#define DUMP(kind, tex, r8, g8, b8, r2, g2, b2, var, uvw, lod_tri, lod_det, ao0, ao1, ao2)              \
    do {                                                                                            \
        float color[4] = {r8 / 255.0f, g8 / 255.0f, b8 / 255.0f, 1.0f};                             \
        float color2[4] = {r2 / 255.0f, g2 / 255.0f, b2 / 255.0f, 1.0f};                            \
        float ao[3] = {ao0, ao1, ao2};                                                              \
        printf("%s", n++ ? ",\n    " : "");                                                         \
        lower_string(#kind);                                                                        \
        printf(": {\"texture\": ");                                                                 \
        if (strcmp(#tex, "NONE")) lower_string(#tex);                                               \
        else printf("null");                                                                        \
        printf(", \"color\": [%.9g, %.9g, %.9g, %.9g], ", (double)color[0],                        \
               (double)color[1], (double)color[2], (double)color[3]);                               \
        printf("\"color2\": [%.9g, %.9g, %.9g, %.9g], ", (double)color2[0], (double)color2[1],         \
               (double)color2[2], (double)color2[3]);                                               \
        printf("\"ao\": [%.9g, %.9g, %.9g], \"variant\": ", (double)ao[0], (double)ao[1], (double)ao[2]); \
        lower_string(#var);                                                                         \
        printf(", \"uv_world\": %.9g, \"lod\": ", (double)(uvw));                                   \
        if ((lod_tri) > 0) printf("{\"triangles\": %d, \"detail\": %.9g}", lod_tri, (double)(lod_det)); \
        else printf("null");                                                                        \
        printf("}");                                                                                \
    } while (0);

int main(int argc, char **argv)
{
    printf("{\n  \"sky_rgb8\": [%d, %d, %d],\n", UC_SKY_R8, UC_SKY_G8, UC_SKY_B8);
    printf("  \"sky\": [%.9g, %.9g, %.9g],\n", (double)(UC_SKY_R8 / 255.0f), (double)(UC_SKY_G8 / 255.0f),
           (double)(UC_SKY_B8 / 255.0f));
    printf("  \"camera\": [");
    for (int i = 1; i < argc; i++) {
        float t = strtof(argv[i], NULL);
        ur_camera c;
        ur_camera_reference(&c, t);
        printf("%s\n    {\"t\": %.9g, ", i > 1 ? "," : "", (double)t);
        vec3("eye", c.eye);
        printf(", ");
        vec3("target", c.target);
        printf(", ");
        vec3("up", c.up);
        printf(", \"fov_y_deg\": %.9g, \"near_z\": %.9g, \"far_z\": %.9g}", (double)c.fov_y_deg, (double)c.near_z,
               (double)c.far_z);
    }
    printf("\n  ],\n  \"kinds\": {");
    const char *(*const names[3])(int) = {NULL, ur_model_name, ur_pack_model_name};
    static const char *const what[3] = {"gen", "models", "pack_models"};
    for (int w = 0; w < 3; w++) {
        printf("%s\"%s\": [", w ? ", " : "", what[w]);
        for (int k = 0; k < UG_KIND_COUNT; k++) {
            printf("%s", k ? ", " : "");
            string(w ? names[w](k) : ug_kind_name((ug_kind)k));
        }
        printf("]");
    }
    printf("},\n  \"materials\": {\n    ");
    int n = 0;
    UC_MATERIALS(DUMP)
    printf("\n  },\n  \"shader_defines\": {\n    \"foliage_frag\": {\"textured\": ");
    string(UC_DEFINES_FOLIAGE_FRAG_TEXTURED);
    printf(", \"flat\": ");
    string(UC_DEFINES_FOLIAGE_FRAG_FLAT);
    printf(", \"alpha_test\": ");
    string(UC_DEFINES_FOLIAGE_FRAG_ALPHA_TEST);
    printf(", \"alpha_to_coverage\": ");
    string(UC_DEFINES_FOLIAGE_FRAG_ALPHA_TO_COVERAGE);
    printf("},\n    \"terrain_frag\": {\"ground\": ");
    string(UC_DEFINES_TERRAIN_FRAG_GROUND);
    printf(", \"leaf_layer\": ");
    string(UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER);
    printf(", \"leaf_layer_multisampled\": ");
    string(UC_DEFINES_TERRAIN_FRAG_LEAF_LAYER_MULTISAMPLED);
    printf(", \"bake\": ");
    string(UC_DEFINES_TERRAIN_FRAG_BAKE);
    printf("},\n    \"terrain_vert\": {\"world\": ");
    string(UC_DEFINES_TERRAIN_VERT_WORLD);
    printf("}\n  }\n}\n");
    return ferror(stdout) ? 1 : 0;
}
