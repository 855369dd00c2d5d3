/* test_recipe.c - recipe defaults, JSON round trip, partial overrides, every
 * class of error (with the field named), canonical ids, and that
 * docs/recipe.md carries the current field table. */
#include "check.h"
#include "ug.h"

static ug_status parse(const char *json, ug_recipe *r, char *err)
{
    return ug_recipe_parse(json, strlen(json), r, err);
}

static int same(const ug_recipe *a, const ug_recipe *b)
{
    char *ja = ug_recipe_to_json(a, 0), *jb = ug_recipe_to_json(b, 0);
    int eq = ja && jb && !strcmp(ja, jb);
    free(ja);
    free(jb);
    return eq;
}

static void test_defaults(void)
{
    ug_recipe r;
    char err[UG_ERR_SIZE] = "";
    ug_recipe_default(&r);
    CHECK_MSG(ug_recipe_validate(&r, err) == UG_OK, "%s", err);
    CHECK(r.extent[0] == 15.0f && r.grid[1] == 256);
    CHECK(r.foliage[UG_TREE].limit == 60 && r.foliage[UG_TREE].bounds[2] == 22.5f);
    CHECK(r.foliage[UG_SAPLING].density == 22.0f && r.foliage[UG_SAPLING].channel == UG_CH_GREEN);
    CHECK(r.foliage[UG_BUSH].channel == UG_CH_GREEN && r.foliage[UG_BUSH].channel_bias == 0.05f);
    CHECK(r.map.axes == UG_AXES_TOP_DOWN);
    CHECK(ug_recipe_validate(NULL, err) == UG_ERR_INVALID);
    /* An empty object is the default recipe. */
    ug_recipe p;
    CHECK(parse("{}", &p, err) == UG_OK);
    CHECK(same(&p, &r));
    CHECK(parse(" {\"$comment\": \"hi\", \"$schema\": 3, \"version\": 1}\n", &p, err) == UG_OK);
    CHECK(same(&p, &r));
}

static void test_round_trip(void)
{
    ug_recipe r, p;
    char err[UG_ERR_SIZE] = "";
    ug_recipe_default(&r);
    /* awkward values: not exactly representable, negative, tiny */
    r.detail.amplitude = 0.1234567f;
    r.rocks.mask_threshold = -0.3f;
    r.foliage[UG_SHRUB].scale[0] = 0.001f;
    r.foliage[UG_BUSH].channel = UG_CH_ALPHA;
    r.foliage[UG_TREE].bounds[0] = -2.5f;
    r.grid[0] = 100;
    r.map.axes = UG_AXES_ROW_X;
    for (int documented = 0; documented < 2; documented++) {
        char *j = ug_recipe_to_json(&r, documented);
        CHECK(j != NULL);
        CHECK_MSG(parse(j, &p, err) == UG_OK, "%s", err);
        CHECK(!memcmp(&p, &r, sizeof r));
        if (documented) {
            CHECK(strstr(j, "\"$comment\"") != NULL);
            CHECK(strstr(j, "limit: integer [0, 200000]") != NULL);
        } else {
            CHECK(strstr(j, "$comment") == NULL);
            static const char head[] =
                "{\"version\":1,\"extent\":[15, 15],\"grid\":[100, 256],\"map\":{\"axes\":\"row-x\"},\"height\":";
            CHECK(!strncmp(j, head, sizeof head - 1));
        }
        free(j);
    }
    /* Same recipe -> same bytes; complete: every group present. */
    char *a = ug_recipe_to_json(&r, 0), *b = ug_recipe_to_json(&p, 0);
    CHECK(a && b && !strcmp(a, b));
    static const char *groups[] = {"\"height\":", "\"base\":", "\"detail\":", "\"rocks\":",
                                   "\"variant\":", "\"leaf_layer\":", "\"foliage\":",
                                   "\"sapling\":", "\"bush\":", "\"shrub\":", "\"tree\":"};
    for (size_t i = 0; i < sizeof groups / sizeof groups[0]; i++)
        CHECK_MSG(a && strstr(a, groups[i]), "%s missing", groups[i]);
    free(a);
    free(b);
}

static void test_partial_override(void)
{
    ug_recipe r, d;
    char err[UG_ERR_SIZE] = "";
    ug_recipe_default(&d);
    CHECK_MSG(parse("{\"foliage\":{\"tree\":{\"limit\":120,\"channel\":\"green\"}},"
                    "\"height\":{\"rocks\":{\"mask\":{\"octaves\":2}}},\"grid\":[64,32]}",
                    &r, err) == UG_OK,
              "%s", err);
    CHECK(r.foliage[UG_TREE].limit == 120);
    CHECK(r.foliage[UG_TREE].channel == UG_CH_GREEN);
    CHECK(r.rocks.mask.octaves == 2 && r.rocks.mask.frequency == d.rocks.mask.frequency);
    CHECK(r.grid[0] == 64 && r.grid[1] == 32);
    /* everything else untouched */
    r.foliage[UG_TREE].limit = d.foliage[UG_TREE].limit;
    r.foliage[UG_TREE].channel = d.foliage[UG_TREE].channel;
    r.rocks.mask.octaves = d.rocks.mask.octaves;
    r.grid[0] = d.grid[0];
    r.grid[1] = d.grid[1];
    CHECK(!memcmp(&r, &d, sizeof r));
    /* integers are accepted for numbers */
    CHECK(parse("{\"extent\":[20,10.5]}", &r, err) == UG_OK);
    CHECK(r.extent[0] == 20.0f && r.extent[1] == 10.5f);
}

/* parse must fail with this status and exactly this message */
static void expect(const char *json, ug_status want, const char *msg)
{
    ug_recipe r;
    char err[UG_ERR_SIZE] = "";
    ug_status s = parse(json, &r, err);
    CHECK_MSG(s == want, "%s: status %d, want %d (%s)", json, s, want, err);
    CHECK_MSG(!strcmp(err, msg), "%s:\n  got  '%s'\n  want '%s'", json, err, msg);
    ug_recipe d;
    ug_recipe_default(&d);
    CHECK(!memcmp(&r, &d, sizeof r)); /* out left at the defaults */
}

static void test_errors(void)
{
    expect("{\"foliage\":{\"tree\":{\"limit\":-3}}}", UG_ERR_INVALID,
           "foliage.tree.limit: expected an integer in [0, 200000], got -3");
    expect("{\"foliage\":{\"tree\":{\"limit\":2.5}}}", UG_ERR_INVALID,
           "foliage.tree.limit: expected an integer in [0, 200000], got 2.5");
    expect("{\"foliage\":{\"tree\":{\"limit\":\"60\"}}}", UG_ERR_INVALID,
           "foliage.tree.limit: expected an integer in [0, 200000], got \"60\"");
    expect("{\"foliage\":{\"bush\":{\"colour\":1}}}", UG_ERR_INVALID,
           "foliage.bush.colour: unknown key");
    expect("{\"foliage\":{\"fern\":{}}}", UG_ERR_INVALID, "foliage.fern: unknown key");
    expect("{\"extra\":true}", UG_ERR_INVALID, "extra: unknown key");
    expect("{\"height\":{\"detail\":{\"noise\":{\"frequency\":true}}}}", UG_ERR_INVALID,
           "height.detail.noise.frequency: expected a number in [0, 1000], got a boolean");
    expect("{\"height\":{\"detail\":[]}}", UG_ERR_INVALID,
           "height.detail: expected an object, got an array");
    expect("{\"height\":{\"base\":{\"channel\":\"purple\"}}}", UG_ERR_INVALID,
           "height.base.channel: expected one of none, red, green, blue, alpha, got \"purple\"");
    expect("{\"variant\":{\"channel\":2}}", UG_ERR_INVALID,
           "variant.channel: expected one of none, red, green, blue, alpha, got 2");
    expect("{\"map\":{\"axes\":\"sideways\"}}", UG_ERR_INVALID,
           "map.axes: expected one of top-down, row-x, got \"sideways\"");
    expect("{\"map\":{\"axes\":1}}", UG_ERR_INVALID, "map.axes: expected one of top-down, row-x, got 1");
    expect("{\"map\":\"row-x\"}", UG_ERR_INVALID, "map: expected an object, got \"row-x\"");
    expect("{\"map\":{\"orientation\":\"row-x\"}}", UG_ERR_INVALID, "map.orientation: unknown key");
    expect("{\"extent\":[15]}", UG_ERR_INVALID,
           "extent: expected an array of 2 numbers in [1, 1000], got an array of 1");
    expect("{\"extent\":15}", UG_ERR_INVALID,
           "extent: expected an array of 2 numbers in [1, 1000], got 15");
    expect("{\"extent\":[15, 0.5]}", UG_ERR_INVALID,
           "extent[1]: expected a number in [1, 1000], got 0.5");
    expect("{\"grid\":[4096, 256]}", UG_ERR_INVALID,
           "grid[0]: expected an integer in [2, 2048], got 4096");
    expect("{\"leaf_layer\":{\"min\":1e999}}", UG_ERR_INVALID,
           "leaf_layer.min: expected a finite number in [0, 10]");
    expect("{\"leaf_layer\":{\"noise\":{\"octaves\":-1e999}}}", UG_ERR_INVALID,
           "leaf_layer.noise.octaves: expected a finite number in [1, 12]");
    expect("{\"foliage\":{\"shrub\":{\"scale\":[3, 1.5]}}}", UG_ERR_INVALID,
           "foliage.shrub.scale: expected [min, max] with min <= max, got [3, 1.5]");
    expect("{\"foliage\":{\"tree\":{\"bounds\":[5, 0, 2, 10]}}}", UG_ERR_INVALID,
           "foliage.tree.bounds: expected x0 < x1, got x0 = 5, x1 = 2");
    expect("{\"foliage\":{\"tree\":{\"bounds\":[0, 3, 10, 3]}}}", UG_ERR_INVALID,
           "foliage.tree.bounds: expected y0 < y1, got y0 = 3, y1 = 3");
    expect("{\"version\":2}", UG_ERR_INVALID, "version: expected 1, got 2");
    expect("{\"grid\":[8,8],\"grid\":[9,9]}", UG_ERR_INVALID, "grid: duplicate key");
    /* allocation limits: density * area * (gain + bias) + chunks */
    expect("{\"foliage\":{\"bush\":{\"density\":1000,\"channel\":\"none\"}}}", UG_ERR_LIMIT,
           "foliage.bush: up to 235000 instances could be drawn (density * bounds area * "
           "(channel_gain + channel_bias) + chunks[0] * chunks[1]), the limit is 200000");
    expect("{\"foliage\":{\"sapling\":{\"density\":0,\"chunks\":[1000,1000]}}}", UG_ERR_LIMIT,
           "foliage.sapling: up to 1000000 instances could be drawn (density * bounds area * "
           "(channel_gain + channel_bias) + chunks[0] * chunks[1]), the limit is 200000");
    /* syntax */
    expect("", UG_ERR_FORMAT, "recipe: invalid JSON at offset 0: empty document");
    expect("{\"grid\":[8,8]", UG_ERR_FORMAT, "recipe: invalid JSON at offset 13: unexpected end of the document");
    expect("{} {}", UG_ERR_FORMAT, "recipe: invalid JSON at offset 3: trailing data after the document");
    expect("[1,2]", UG_ERR_INVALID, "recipe: expected a JSON object at the top level, got an array");
    ug_recipe r;
    char err[UG_ERR_SIZE];
    CHECK(ug_recipe_parse("{}\0{}", 5, &r, err) == UG_ERR_FORMAT);
    CHECK(ug_recipe_parse(NULL, 3, &r, err) == UG_ERR_INVALID);
    CHECK(ug_recipe_parse("{}", 2, NULL, err) == UG_ERR_INVALID);
    /* size limit, checked before parsing */
    size_t n = UG_RECIPE_MAX_BYTES + 1;
    char *big = malloc(n);
    memset(big, ' ', n);
    big[0] = '{';
    big[n - 1] = '}';
    CHECK(ug_recipe_parse(big, n, &r, err) == UG_ERR_LIMIT);
    CHECK_STR(err, "recipe: 65537 bytes, the limit is 65536 bytes");
    CHECK(ug_recipe_parse(big, n - 1, &r, err) == UG_ERR_FORMAT);
    big[n - 2] = '}';
    CHECK(ug_recipe_parse(big, n - 1, &r, err) == UG_OK);
    free(big);
    /* deep nesting is bounded by cJSON and by the field table */
    char deep[2100];
    for (int i = 0; i < 1000; i++)
        deep[i] = '[';
    for (int i = 0; i < 1000; i++)
        deep[1000 + i] = ']';
    deep[2000] = '\0';
    CHECK(parse(deep, &r, err) != UG_OK);
    /* validate catches what C code can set */
    ug_recipe_default(&r);
    r.foliage[UG_SHRUB].channel = (ug_channel)9;
    CHECK(ug_recipe_validate(&r, err) == UG_ERR_INVALID);
    CHECK(strstr(err, "foliage.shrub.channel") != NULL);
    ug_recipe_default(&r);
    r.variant.noise.frequency = (float)NAN;
    CHECK(ug_recipe_validate(&r, err) == UG_ERR_INVALID);
    CHECK_STR(err, "variant.noise.frequency: expected a finite number in [0, 1000]");
    ug_recipe_default(&r);
    r.map.axes = (ug_axes)2;
    CHECK(ug_recipe_validate(&r, err) == UG_ERR_INVALID);
    CHECK_STR(err, "map.axes: expected one of top-down, row-x, got 2");
}

static void test_id(void)
{
    ug_recipe r, p;
    char a[65], b[65], err[UG_ERR_SIZE];
    ug_recipe_default(&r);
    ug_recipe_id(&r, a);
    CHECK(strlen(a) == 64);
    for (int i = 0; i < 64; i++)
        CHECK((a[i] >= '0' && a[i] <= '9') || (a[i] >= 'a' && a[i] <= 'f'));
    /* whitespace, key order, comments and number spelling do not matter */
    CHECK(parse("{ \"grid\" : [ 256 , 256.0 ],\n\t\"extent\": [1.5e1, 15], \"$comment\": \"x\" }",
                &p, err) == UG_OK);
    ug_recipe_id(&p, b);
    CHECK_STR(a, b);
    /* the map's orientation is part of the id */
    CHECK(parse("{\"map\": {\"axes\": \"row-x\"}}", &p, err) == UG_OK);
    ug_recipe_id(&p, b);
    CHECK(strcmp(a, b) != 0);
    CHECK(parse("{\"map\": {\"axes\": \"top-down\"}}", &p, err) == UG_OK);
    ug_recipe_id(&p, b);
    CHECK_STR(a, b);
    char *doc = ug_recipe_to_json(&r, 1);
    CHECK(parse(doc, &p, err) == UG_OK);
    free(doc);
    ug_recipe_id(&p, b);
    CHECK_STR(a, b);
    /* any change changes it */
    p.foliage[UG_BUSH].stretch[0] = 0.91f;
    ug_recipe_id(&p, b);
    CHECK(strcmp(a, b) != 0);
    /* -0 and 0 are the same recipe */
    ug_recipe_default(&p);
    p.foliage[UG_TREE].bounds[0] = -0.0f;
    ug_recipe_id(&p, b);
    CHECK_STR(a, b);
    /* the id is the SHA-256 of the canonical JSON */
    char *j = ug_recipe_to_json(&r, 0);
    ug_sha256_hex(j, strlen(j), b);
    free(j);
    CHECK_STR(a, b);
}

static void test_doc_markdown_in_docs(void)
{
    char *md = ug_recipe_doc_markdown();
    CHECK(md != NULL);
    CHECK(strstr(md, "| `foliage.tree.limit` | integer |  | [0, 200000] | `60` |") != NULL);
    FILE *f = fopen(UNDERSTORY_SOURCE_DIR "/docs/recipe.md", "rb");
    CHECK_MSG(f != NULL, "docs/recipe.md missing");
    if (f && md) {
        static char doc[1 << 17];
        size_t n = fread(doc, 1, sizeof doc - 1, f);
        doc[n] = '\0';
        CHECK_MSG(strstr(doc, md) != NULL,
                  "docs/recipe.md does not contain the current table: regenerate it with "
                  "`understory recipe --doc` (see docs/recipe.md)");
    }
    if (f)
        fclose(f);
    free(md);
}

/* The strict syntax check (ug_json_check_strict) before cJSON: what cJSON
 * would take but RFC 8259 (or a recipe's text) does not. */
static void strict_case(const char *json, size_t len, int ok, const char *why)
{
    char err[UG_ERR_SIZE] = "";
    ug_status st = ug_json_check_strict(json, len, err);
    CHECK_MSG(ok ? st == UG_OK : st == UG_ERR_FORMAT, "%s: %s", why, err);
    if (!ok) {
        CHECK_MSG(strstr(err, "offset") != NULL, "%s: %s", why, err);
        /* the message never quotes the input: plain ASCII */
        for (const char *p = err; *p; p++)
            CHECK_MSG((unsigned char)*p >= 0x20 && (unsigned char)*p < 0x7f, "%s: byte in %s", why, err);
        ug_recipe r;
        char e2[UG_ERR_SIZE] = "";
        CHECK_MSG(ug_recipe_parse(json, len, &r, e2) == UG_ERR_FORMAT, "%s: parse %s", why, e2);
    }
}
#define STRICT(lit, ok) strict_case(lit, sizeof lit - 1, ok, #lit)

static void test_strict_json(void)
{
    STRICT("{}", 1);
    STRICT(" {\"a\": [1, -0.5, 2e3, 1E+2, 0, -0, true, false, null, \"x\", {}], \"b\": {\"c\": []}}\n", 1);
    STRICT("{\"s\":\"caf\xc3\xa9 \xe6\x9c\xa8 \xf0\x9f\x8c\xb2 \x7f\"}", 1);
    STRICT("{\"s\":\"\\\" \\\\ \\/ \\b \\f \\n \\r \\t \\u00e9 \\ud83c\\udf32\"}", 1);
    STRICT("1", 1);   /* syntax only: the object is required later */
    /* numbers */
    STRICT("{\"a\":01}", 0);
    STRICT("{\"a\":-015}", 0);
    STRICT("{\"a\":00}", 0);
    STRICT("{\"a\":15.}", 0);
    STRICT("{\"a\":15.e1}", 0);
    STRICT("{\"a\":.5}", 0);
    STRICT("{\"a\":+1}", 0);
    STRICT("{\"a\":1e}", 0);
    STRICT("{\"a\":-}", 0);
    STRICT("{\"a\":0x10}", 0);
    STRICT("{\"a\":NaN}", 0);
    STRICT("{\"a\":Infinity}", 0);
    STRICT("{\"a\":1.5.5}", 0);
    STRICT("{\"a\":truex}", 0);
    /* strings */
    STRICT("{\"a\":\"x\\u0000y\"}", 0);
    STRICT("{\"a\\u0000\":1}", 0);
    STRICT("{\"a\":\"x\x01y\"}", 0);
    STRICT("{\"a\":\"x\ty\"}", 0);
    STRICT("{\"a\":\"x\ny\"}", 0);
    STRICT("{\"a\":\"\xff\"}", 0);
    STRICT("{\"a\":\"\x80\"}", 0);
    STRICT("{\"a\":\"\xc3\"}", 0);
    STRICT("{\"a\":\"\xc0\xaf\"}", 0);
    STRICT("{\"a\":\"\xed\xa0\x80\"}", 0);
    STRICT("{\"a\":\"\xf4\x90\x80\x80\"}", 0);
    STRICT("{\"\xff\xfe\":1}", 0);
    STRICT("{\"a\":\"\\ud800\"}", 0);
    STRICT("{\"a\":\"\\udc00\"}", 0);
    STRICT("{\"a\":\"\\ud800\\u0041\"}", 0);
    STRICT("{\"a\":\"\\x41\"}", 0);
    STRICT("{\"a\":\"\\u12\"}", 0);
    STRICT("{\"a\":\"open}", 0);
    /* structure */
    STRICT("", 0);
    STRICT("   ", 0);
    STRICT("{", 0);
    STRICT("{\"a\":1,}", 0);
    STRICT("[1,]", 0);
    STRICT("{\"a\" 1}", 0);
    STRICT("{'a':1}", 0);
    STRICT("{a:1}", 0);
    STRICT("{}x", 0);
    STRICT("{} {}", 0);
    STRICT("{}//", 0);
    STRICT("{/*c*/}", 0);
    STRICT("{\"a\":1]", 0);
    STRICT("[1}", 0);
    STRICT("]", 0);
    /* depth: 64 levels pass, 65 do not */
    char deep[200];
    for (int n = 64; n <= 65; n++) {
        memset(deep, '[', (size_t)n);
        memset(deep + n, ']', (size_t)n);
        strict_case(deep, (size_t)(2 * n), n == 64, n == 64 ? "64 deep" : "65 deep");
    }
    /* the canonical JSON of a recipe passes */
    ug_recipe r;
    ug_recipe_default(&r);
    for (int documented = 0; documented < 2; documented++) {
        char *j = ug_recipe_to_json(&r, documented);
        CHECK(j != NULL);
        if (j)
            strict_case(j, strlen(j), 1, "canonical JSON");
        free(j);
    }
}

int main(void)
{
    RUN(test_defaults);
    RUN(test_round_trip);
    RUN(test_partial_override);
    RUN(test_errors);
    RUN(test_strict_json);
    RUN(test_id);
    RUN(test_doc_markdown_in_docs);
    return REPORT();
}
