/*
 * ug.h - Understory generation library: public API.
 *
 * Pure C11. No GL, no HTTP, no globals, no clock, no rand(): every output is a
 * pure function of (seed, scene map, recipe) and is byte-identical across
 * compilers, optimisation levels and machines (IEEE-754 binary32, round to
 * nearest, no FMA contraction; the library owns its sin/cos).
 *
 * Units are metres, z is up. World x and y span [0, extent[0]] x [0, extent[1]].
 *
 * Conventions (see docs/formats.md for the byte-level specification):
 *  - Grids are row-major float32: sample (i, j), i the column along world x,
 *    j the row along world y, is at index j * width + i and sits at the texel
 *    centre ((i + 0.5) * extent[0] / width, (j + 0.5) * extent[1] / height).
 *  - Scene maps are RGBA8, row-major, top row first, "seen from above"
 *    (recipe map.axes "top-down", the default; "row-x" maps are turned into
 *    this first, ug_map_top_down): column u runs along +x (left to right),
 *    the top row is the far edge y = extent[1] and the bottom row is y = 0.
 *    The camera corner (0, 0) is the image's bottom-left. Maps are sampled
 *    bilinearly at texel centres, clamped to the edge.
 *  - The ground surface between samples is the renderer's triangle mesh: see
 *    ug_ground_height().
 *
 * Errors: functions return UG_OK (0) or a negative ug_status and, when `err`
 * is not NULL, write a NUL-terminated message into it. Nothing prints, exits
 * or aborts on bad input.
 *
 * Ownership: _create/_destroy pairs for heap objects; destroy(NULL) is a no-op.
 */
#ifndef UG_H
#define UG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped whenever any output changes on purpose. Part of every output. */
#define UG_GENERATOR_VERSION "understory-gen/4"

typedef enum ug_status {
    UG_OK = 0,
    UG_ERR_INVALID = -1,   /* bad argument or input value */
    UG_ERR_NOMEM = -2,     /* allocation failed */
    UG_ERR_LIMIT = -3,     /* input exceeds a documented limit */
    UG_ERR_FORMAT = -4,    /* not the expected format (e.g. not a PNG) */
    UG_ERR_CORRUPT = -5,   /* right format, damaged content (CRC, truncation) */
    UG_ERR_IO = -6         /* file could not be read or written */
} ug_status;

/* Error buffers passed as `char err[UG_ERR_SIZE]`. */
#define UG_ERR_SIZE 256

/* The one way every module of the project (gen, render, server, viewer)
 * reports an error message: printf into err, cut to UG_ERR_SIZE bytes;
 * err NULL = the caller does not want the message. */
void ug_errf(char *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* ----------------------------------------------------------- text values */

/* The text forms of the inputs, shared by the command line, the server and
 * the viewer (one parser each). All return 0, or -1 leaving *out as it was.
 * Seed: a canonical decimal uint32, digits only, no sign, spaces or leading
 * zero (except "0"), at most 4294967295. */
int ug_parse_seed(const char *s, uint32_t *out);
/* Decimal integer of 1..9 digits (no sign) in [lo, hi]. */
int ug_parse_int(const char *s, int lo, int hi, int *out);
/* A finite float in plain decimal (strtof's syntax without hex, inf, nan). */
int ug_parse_float(const char *s, float *out);
/* "x,y,z": three ug_parse_float values, the whole shorter than 128 bytes. */
int ug_parse_vec3(const char *s, float v[3]);

/* ---------------------------------------------------------------- hashing */

/* 32-bit hash of a byte string mixed with a seed (deterministic, fast). */
uint32_t ug_hash_bytes(uint32_t seed, const void *data, size_t len);
/* Sub-seed of a named layer: ug_hash_bytes(seed, name, strlen(name)). */
uint32_t ug_subseed(uint32_t seed, const char *name);

/* ----------------------------------------------------------------- images */

/* Decoding limits for scene maps (outside input). */
#define UG_MAP_MAX_DIM 4096               /* pixels per side */
#define UG_MAP_MAX_BYTES (16u << 20)      /* encoded file size */

/* An RGBA8 image, row-major, top row first, 4 bytes per pixel, no padding. */
typedef struct ug_image {
    int width, height;
    uint8_t *rgba;           /* width * height * 4 bytes; owned (ug_image_free) */
} ug_image;

/* Decode a PNG of any colour type and bit depth into RGBA8 (16-bit channels
 * are reduced to 8 bits, palette and grey expanded, missing alpha = 255).
 * Rejects anything over UG_MAP_MAX_BYTES / UG_MAP_MAX_DIM, non-PNGs, bad CRCs,
 * truncation and trailing garbage inside IDAT, before any unbounded allocation.
 * On failure `out` is left zeroed. */
ug_status ug_png_decode(const void *data, size_t len, ug_image *out, char *err);
/* Read and decode a file (same limits). */
ug_status ug_png_load(const char *path, ug_image *out, char *err);
void ug_image_free(ug_image *img);

/* Encoders. Output buffer is malloc'd; caller frees with free().
 * level: zlib level 0-9, filter: PNG_FILTER_* mask or -1 for libpng default. */
ug_status ug_png_encode_rgba8(const uint8_t *rgba, int width, int height, int stride_bytes,
                              int level, int filter, uint8_t **out, size_t *out_len, char *err);
/* As ug_png_encode_rgba8 with a zlib strategy: -1 libpng's choice (what
 * ug_png_encode_rgba8 uses: Z_FILTERED when rows are filtered, else
 * Z_DEFAULT_STRATEGY), 0 Z_DEFAULT_STRATEGY, 1 Z_FILTERED, 2 Z_HUFFMAN_ONLY,
 * 3 Z_RLE, 4 Z_FIXED.
 * For renders, level 1 + PNG_FILTER_UP + Z_RLE (3) is about 1.4x faster than
 * level 1 + PNG_FILTER_UP with libpng's strategy, for 2% more bytes
 * (docs/formats.md, "PNG encoding speed"). */
ug_status ug_png_encode_rgba8_ex(const uint8_t *rgba, int width, int height, int stride_bytes,
                                 int level, int filter, int strategy,
                                 uint8_t **out, size_t *out_len, char *err);
/* An opaque RGBA8 image written as an 8-bit RGB PNG (alpha dropped by
 * libpng's filler transform, no copy), with level / filter / strategy as in
 * ug_png_encode_rgba8_ex. The server's render PNGs use level 1,
 * PNG_FILTER_UP, strategy 2 (Z_HUFFMAN_ONLY): docs/rendering.md. */
ug_status ug_png_encode_rgb_from_rgba(const uint8_t *rgba, int width, int height, int stride_bytes,
                                      int level, int filter, int strategy,
                                      uint8_t **out, size_t *out_len, char *err);
/* The same file format as ug_png_encode_rgb_from_rgba with PNG_FILTER_UP,
 * compressed in `bands` horizontal bands at once (band i on its own
 * thread): each band is a raw deflate stream ended by a sync flush, the
 * last by Z_FINISH, joined into one zlib stream (adler32_combine) and
 * framed by libpng. The bytes depend on the band count, not on the number
 * of cores; any PNG decoder reads them. 1..UG_PNG_MAX_BANDS bands. */
#define UG_PNG_MAX_BANDS 8
ug_status ug_png_encode_rgb_up_bands(const uint8_t *rgba, int width, int height, int stride_bytes,
                                     int level, int strategy, int bands,
                                     uint8_t **out, size_t *out_len, char *err);
ug_status ug_png_encode_gray16(const uint16_t *px, int width, int height,
                               const char *const *text_kv, /* NULL or key,value,...,NULL */
                               uint8_t **out, size_t *out_len, char *err);

/* The default scene map, embedded in the library (assets/default-map.png). */
const uint8_t *ug_default_map_png(size_t *len);

/* ----------------------------------------------------------------- recipe */

typedef enum ug_channel { UG_CH_NONE = 0, UG_CH_RED, UG_CH_GREEN, UG_CH_BLUE, UG_CH_ALPHA } ug_channel;

typedef enum ug_kind { UG_SAPLING = 0, UG_BUSH, UG_SHRUB, UG_TREE, UG_KIND_COUNT } ug_kind;

/* How a scene map's pixels lie on the square (recipe field map.axes,
 * docs/recipe.md):
 *  - UG_AXES_TOP_DOWN ("top-down", the default): seen from above, column u
 *    along +x, the top row the far edge y = extent[1], so the corner (0, 0)
 *    is the image's bottom-left;
 *  - UG_AXES_ROW_X ("row-x", the original demo's artist maps): the pixel row
 *    (from the top) along +x, the column along +y, so the corner (0, 0) is
 *    the image's top-left.
 * Generation turns a row-x map into the top-down one first
 * (ug_map_top_down); everything after reads top-down. */
typedef enum ug_axes { UG_AXES_TOP_DOWN = 0, UG_AXES_ROW_X } ug_axes;

/* The same map in the top-down convention: for UG_AXES_ROW_X, a W x H
 * row-x map becomes the H x W image whose pixel (column u, row v) is the
 * source's (column W - 1 - v, row u) (a transpose and a flip: a rotation).
 * out is malloc'd (ug_image_free); UG_ERR_INVALID for another axes value or
 * a bad image, UG_ERR_NOMEM. */
ug_status ug_map_top_down(const ug_image *map, ug_axes axes, ug_image *out, char *err);
/* "sapling", "bush", "shrub", "tree"; NULL when out of range. */
const char *ug_kind_name(ug_kind k);
/* -1 when unknown. */
int ug_kind_from_name(const char *name);

/* Fractal sum: octaves of noise, frequency in cycles per metre. */
typedef struct ug_fbm {
    int octaves;        /* 1..12 */
    float frequency;    /* first octave, 1/m */
    float lacunarity;   /* frequency multiplier per octave (default 2) */
    float persistence;  /* amplitude multiplier per octave (default 0.5) */
} ug_fbm;

typedef struct ug_foliage_recipe {
    float density;       /* instances per m^2 before multipliers. Default per kind. */
    ug_fbm noise;        /* density noise (Perlin fbm). Default {4, 0.2, 2, 0.5} */
    ug_channel channel;  /* scene-map multiplier channel, NONE for none */
    float channel_gain;  /* multiplier = gain * C^2 + bias. Default 2 */
    float channel_bias;  /* Default 0.1 */
    float scale[2];      /* uniform scale range [min, max] */
    float stretch[2];    /* extra z stretch range [min, max] */
    int limit;           /* max instances, 0 = none */
    float bounds[4];     /* x0, y0, x1, y1 in metres */
    int chunks[2];       /* sampling chunks along x and y. Default 100 x 100 */
} ug_foliage_recipe;

/* What lies outside the scene map in a world (ug_world.h, docs/recipe.md). */
typedef enum ug_outside {
    UG_OUTSIDE_CLAMP = 0,  /* the edge texels continue outwards */
    UG_OUTSIDE_REPEAT,     /* the map tiles the plane */
    UG_OUTSIDE_MIRROR,     /* the map tiles the plane, mirrored every other period */
    UG_OUTSIDE_PROCEDURAL, /* low-frequency noise stands in for r, g, b */
    UG_OUTSIDE_COUNT
} ug_outside;

/* World-only parameters (tiles, gen/ug_world.h). Scenes ignore them, and the
 * canonical JSON leaves them out while they hold their defaults, so they
 * change no scene and no existing recipe id. Defaults in docs/recipe.md. */
typedef struct ug_world_recipe {
    struct {
        float extent[2];     /* metres covered by the map; 0 = the recipe's extent. Default 0, 0 */
        int outside;         /* ug_outside. Default UG_OUTSIDE_PROCEDURAL */
        float blend;         /* procedural: edge-to-noise blend width, metres. Default 15 */
        float mean[3];       /* procedural r, g, b = clamp(mean + amplitude * fbm, 0, 1) */
        float amplitude[3];  /* Default mean {0.25, 0.5, 0.45}, amplitude {0.4, 0.5, 0.5} */
        ug_fbm noise;        /* value fbm. Default {4, 0.02, 2, 0.5} */
    } map;
    float lod_min_samples;   /* at level L >= 1 an instance survives when
                                size * scale * stretch >= this * sample spacing. Default 4 */
    struct {
        float size;          /* model size at scale 1, metres. Default 0.7, 0.2, 0.3, 6.7 */
        float spacing;       /* 0: chunk sampling; > 0: jittered grid of this cell side, metres.
                                Default 0 except tree 2.9 (the scene's limit of 60 per 22.5 m square) */
        float min_distance;  /* jittered grid: minimum distance, <= spacing. Default 1 */
    } foliage[UG_KIND_COUNT];
} ug_world_recipe;

/* Every parameter of a scene. ug_recipe_default() gives the reference scene;
 * see docs/recipe.md for each field's meaning, range and default. */
typedef struct ug_recipe {
    float extent[2];     /* square size, metres. Default 15 x 15 */
    int grid[2];         /* grid samples along x, y. Default 256 x 256 */
    struct {
        ug_axes axes;    /* how the scene map lies on the square. Default UG_AXES_TOP_DOWN */
    } map;
    struct {
        ug_channel channel; float amplitude;           /* base = amplitude * C^2; RED, 2 */
    } base;
    struct {
        float amplitude, offset; ug_fbm noise;          /* 0.3 * fbm + 0.3; {6, 0.2} */
    } detail;
    struct {
        float amplitude;     /* 0.8: rocks = amplitude * sum over octaves */
        ug_fbm octaves;      /* {3, 0.8, 3.0, 0.3}: fractal sum of rock(p) */
        float rock_gain;     /* 0.2: rock = rock_gain * rockiness * ridges */
        ug_fbm mask;         /* {4, 0.5, 2, 0.5}: rockiness value fbm */
        float mask_threshold;/* 0.5 */
        float mask_gain;     /* 3: rockiness = min(1, gain * max(0, fbm - threshold)) */
    } rocks;
    struct {
        ug_channel channel; float channel_gain;         /* GREEN, 0.3 */
        float noise_amp, offset; ug_fbm noise;          /* 0.5, 0.5, {6, 0.2} */
    } variant;
    struct {
        float min, range; ug_fbm noise;                 /* 0.02 + 0.08 * u; {6, 0.8} */
    } leaf_layer;
    ug_foliage_recipe foliage[UG_KIND_COUNT];
    ug_world_recipe world;   /* worlds only (tiles) */
} ug_recipe;

void ug_recipe_default(ug_recipe *r);
/* Validate every field; on failure `err` names the field and its allowed range. */
ug_status ug_recipe_validate(const ug_recipe *r, char *err);
/* Parse JSON. Starts from the defaults: a partial document overrides only what
 * it names. Unknown keys (other than "$comment"/"$schema"), wrong types and
 * out-of-range values are rejected naming the field (e.g. "foliage.tree.limit:
 * expected an integer in [0, 200000]"). Input is limited to UG_RECIPE_MAX_BYTES. */
#define UG_RECIPE_MAX_BYTES (64u << 10)
ug_status ug_recipe_parse(const char *json, size_t len, ug_recipe *out, char *err);
/* The syntax ug_recipe_parse accepts, checked before cJSON: strict RFC 8259
 * JSON (no leading zeros, "15." or "15.e1", comments, trailing commas, raw
 * control characters or invalid UTF-8 in strings), nested at most 64 deep,
 * and no "\u0000" or unpaired surrogate escapes. UG_OK, or UG_ERR_FORMAT
 * with err giving the offset and the reason (never echoing the input). */
ug_status ug_json_check_strict(const char *json, size_t len, char *err);
/* Complete JSON of a recipe (every field, "$comment"s documenting them when
 * `documented`). Canonical: same recipe -> same bytes. malloc'd; free(). */
char *ug_recipe_to_json(const ug_recipe *r, int documented);
/* Content id of a recipe: lowercase hex SHA-256 of ug_recipe_to_json(r, 0).
 * out must hold 65 bytes. Equal recipes have equal ids whatever their JSON. */
void ug_recipe_id(const ug_recipe *r, char out[65]);
/* Markdown table of every field (path, type, range, default, meaning). */
char *ug_recipe_doc_markdown(void);

/* ------------------------------------------------------------------ scene */

/* Limits that bound every allocation from a recipe. */
#define UG_MAX_GRID 2048                /* grid samples per side */
#define UG_MAX_INSTANCES 200000         /* per kind, after the limit */

typedef struct ug_instances {
    int count;
    float *matrices;     /* count * 16 floats: column-major 4x4 model matrices */
} ug_instances;

/* A generated scene. All arrays owned; free with ug_scene_destroy. */
typedef struct ug_scene {
    uint32_t seed;
    float extent[2];
    int width, height;        /* grid size */
    float *height_map;        /* width * height, metres */
    float *variant_map;       /* width * height, [0, 1] */
    float *leaf_layer_map;    /* width * height, metres (absolute: ground + h2) */
    ug_instances foliage[UG_KIND_COUNT];
    float height_min, height_max;  /* of height_map */
} ug_scene;

/* Timings of one generation, milliseconds (wall clock, filled only when the
 * caller passes a non-NULL pointer; the clock never influences output). */
typedef struct ug_timings {
    double height_ms, variant_ms, leaf_layer_ms, foliage_ms[UG_KIND_COUNT], total_ms;
} ug_timings;

typedef struct ug_generate_desc {
    uint32_t seed;
    const ug_image *map;      /* NULL = a flat map of zeros (all channels 0) */
    const ug_recipe *recipe;  /* NULL = defaults */
    int threads;              /* worker threads, 0 = 1. Output does not depend on it. */
    ug_timings *timings;      /* optional */
} ug_generate_desc;

ug_status ug_scene_generate(const ug_generate_desc *desc, ug_scene **out, char *err);
void ug_scene_destroy(ug_scene *s);

/* Ground height at world (x, y), exactly as the renderer draws it: the
 * terrain mesh has a vertex at every texel centre plus a border ring at x, y =
 * 0 and extent (heights clamped to the edge sample); each cell between
 * vertices (i, j) .. (i+1, j+1) is split along the diagonal from (i, j) to
 * (i+1, j+1); the height is the linear interpolation on that triangle.
 * Points outside the square take the edge height. */
float ug_ground_height(const float *height_map, int width, int height, const float extent[2],
                       float x, float y);

/* ------------------------------------------------------- serialisation */

typedef enum ug_blob {
    UG_BLOB_HEIGHT_F32 = 0, UG_BLOB_VARIANT_F32, UG_BLOB_LEAF_LAYER_F32,
    UG_BLOB_HEIGHT_PNG,
    UG_BLOB_INSTANCES,        /* + kind: UG_BLOB_INSTANCES + UG_TREE */
    UG_BLOB_COUNT = UG_BLOB_INSTANCES + UG_KIND_COUNT
} ug_blob;

/* File name of a blob relative to the manifest: "height.f32", "variant.f32",
 * "leaf_layer.f32", "height.png", "instances/<kind>.bin". */
const char *ug_blob_name(ug_blob b);
/* Serialise one blob exactly as documented in docs/formats.md. malloc'd. */
ug_status ug_scene_blob(const ug_scene *s, ug_blob b, uint8_t **out, size_t *len, char *err);

/* The manifest JSON (docs/formats.md). map_id / recipe_id are "default" or a
 * 64-hex content id. Every url is url_prefix + ug_blob_name(b) + url_suffix,
 * e.g. prefix "" and suffix "" for files, or "/v1/scenes/13/" and
 * "?map=...&recipe=..." for the service. malloc'd NUL-terminated string. */
char *ug_manifest_json(const ug_scene *s, const char *map_id, const char *recipe_id,
                       const char *url_prefix, const char *url_suffix);
/* The service's manifest: ug_manifest_json's keys, then "glb": {"url":
 * url_prefix + "scene.glb" + url_suffix, "type": "model/gltf-binary"}, the
 * scene as a binary glTF file that the service makes on request (a file
 * manifest has none: `understory generate --out` writes no GLB beside it). */
char *ug_manifest_json_served(const ug_scene *s, const char *map_id, const char *recipe_id,
                              const char *url_prefix, const char *url_suffix);

/* gzip (RFC 1952) of bytes at zlib level 1..9 (the transport encoding of
 * blobs); malloc'd, NULL when out of memory. */
uint8_t *ug_gzip(const void *data, size_t len, int level, size_t *out_len);

/* Lowercase hex SHA-256 of bytes (content ids of maps). out: 65 bytes. */
void ug_sha256_hex(const void *data, size_t len, char out[65]);

#ifdef __cplusplus
}
#endif
#endif /* UG_H */
