/* recipe_default.c - the reference scene's parameters (docs/reference.md) and the
 * foliage kind names. */
#include <string.h>

#include "ug.h"
#include "uc_constants.h"   /* the kind names (assets/constants.json) */

/* ug_kind's order is that of the shared constants' "kinds" */
_Static_assert(UC_KIND_COUNT == UG_KIND_COUNT && UC_KIND_SAPLING == UG_SAPLING && UC_KIND_BUSH == UG_BUSH &&
                   UC_KIND_SHRUB == UG_SHRUB && UC_KIND_TREE == UG_TREE,
               "ug_kind and assets/constants.json's kinds disagree");

static const char *const kind_names[UG_KIND_COUNT] = UC_KIND_NAMES;

const char *ug_kind_name(ug_kind k)
{
    return (unsigned)k < UG_KIND_COUNT ? kind_names[k] : NULL;
}

int ug_kind_from_name(const char *name)
{
    for (int k = 0; name && k < UG_KIND_COUNT; k++)
        if (!strcmp(name, kind_names[k]))
            return k;
    return -1;
}

static ug_fbm fbm(int octaves, float frequency, float lacunarity, float persistence)
{
    return (ug_fbm){octaves, frequency, lacunarity, persistence};
}

static ug_foliage_recipe kind(float density, ug_channel ch, float s0, float s1, float z0, float z1,
                              int limit, float x1, float y1)
{
    return (ug_foliage_recipe){
        .density = density,
        .noise = fbm(4, 0.2f, 2.0f, 0.5f),
        .channel = ch,
        .channel_gain = 2.0f,
        .channel_bias = 0.1f,
        .scale = {s0, s1},
        .stretch = {z0, z1},
        .limit = limit,
        .bounds = {0.0f, 0.0f, x1, y1},
        .chunks = {100, 100},
    };
}

void ug_recipe_default(ug_recipe *r)
{
    memset(r, 0, sizeof *r);
    r->extent[0] = r->extent[1] = 15.0f;
    r->grid[0] = r->grid[1] = 256;
    r->base.channel = UG_CH_RED;
    r->base.amplitude = 2.0f;
    r->detail.amplitude = 0.3f;
    r->detail.offset = 0.3f;
    r->detail.noise = fbm(6, 0.2f, 2.0f, 0.5f);
    r->rocks.amplitude = 0.8f;
    r->rocks.octaves = fbm(3, 0.8f, 3.0f, 0.3f);
    r->rocks.rock_gain = 0.2f;
    r->rocks.mask = fbm(4, 0.5f, 2.0f, 0.5f);
    r->rocks.mask_threshold = 0.5f;
    r->rocks.mask_gain = 3.0f;
    r->variant.channel = UG_CH_GREEN;
    r->variant.channel_gain = 0.6f;
    r->variant.noise_amp = 0.5f;
    r->variant.offset = 0.5f;
    r->variant.noise = fbm(6, 0.2f, 2.0f, 0.5f);
    r->leaf_layer.min = 0.02f;
    r->leaf_layer.range = 0.08f;
    r->leaf_layer.noise = fbm(6, 0.8f, 2.0f, 0.5f);
    r->foliage[UG_SAPLING] = kind(22.0f, UG_CH_GREEN, 1.0f, 1.0f, 0.4f, 1.2f, 0, 15.0f, 15.0f);
    r->foliage[UG_SAPLING].channel_bias = 0.02f;
    r->foliage[UG_BUSH] = kind(30.0f, UG_CH_GREEN, 1.0f, 1.0f, 0.9f, 1.0f, 0, 15.0f, 15.0f);
    r->foliage[UG_BUSH].channel_bias = 0.05f;
    r->foliage[UG_SHRUB] = kind(5.0f, UG_CH_GREEN, 1.5f, 3.0f, 0.7f, 1.0f, 0, 15.0f, 15.0f);
    r->foliage[UG_TREE] = kind(1.0f, UG_CH_BLUE, 0.5f, 1.0f, 1.0f, 1.0f, 60, 22.5f, 22.5f);
    /* worlds only (docs/recipe.md, "Worlds") */
    r->world.map.outside = UG_OUTSIDE_PROCEDURAL;
    r->world.map.blend = 15.0f;
    r->world.map.mean[0] = 0.25f;
    r->world.map.mean[1] = 0.5f;
    r->world.map.mean[2] = 0.45f;
    r->world.map.amplitude[0] = 0.4f;
    r->world.map.amplitude[1] = 0.5f;
    r->world.map.amplitude[2] = 0.5f;
    r->world.map.noise = fbm(4, 0.02f, 2.0f, 0.5f);
    r->world.lod_min_samples = 4.0f;
    static const float sizes[UG_KIND_COUNT] = {0.7f, 0.2f, 0.3f, 6.7f};
    for (int k = 0; k < UG_KIND_COUNT; k++) {
        r->world.foliage[k].size = sizes[k];
        r->world.foliage[k].min_distance = 1.0f;
    }
    r->world.foliage[UG_TREE].spacing = 2.9f;
}
