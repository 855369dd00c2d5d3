/* test_assets_pack.c - the asset pack document (render/ur_pack.h): the
 * canonical form byte for byte (golden), the same id whatever the key
 * order, spacing, number spelling or defaults left out, round trips, and
 * every rule's error naming its field. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ug.h"
#include "ur_pack.h"

#define A "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
#define B "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"
#define C "ffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffffff"

static char *canon(const char *json, char id[65])
{
    ur_pack p;
    char err[UG_ERR_SIZE] = "";
    if (ur_pack_parse(json, strlen(json), &p, err) != UG_OK) {
        fprintf(stderr, "parse: %s\n", err);
        return NULL;
    }
    if (id) CHECK(ur_pack_id(&p, id) == 0);
    return ur_pack_to_json(&p);
}

static void test_canonical_bytes(void)
{
    const char *in = "{\n  \"models\": {\"tree\": {\"scale\": 0.5, \"file\": \"" B "\", \"up\": \"y\"},\n"
                     "              \"sapling\": {\"file\": \"" C "\"}},\n"
                     "  \"textures\": {\"leaf_shrub\": \"" A "\", \"bark\": \"" B "\"}\n}\n";
    char id[65];
    char *j = canon(in, id);
    const char *want = "{\"textures\":{\"bark\":\"" B "\",\"leaf_shrub\":\"" A "\"},"
                       "\"models\":{\"sapling\":{\"file\":\"" C "\",\"up\":\"z\",\"scale\":1},"
                       "\"tree\":{\"file\":\"" B "\",\"up\":\"y\",\"scale\":0.5}}}";
    CHECK_STR(j, want);
    /* the id is the SHA-256 of exactly those bytes */
    char hex[65];
    ug_sha256_hex(want, strlen(want), hex);
    CHECK_STR(id, hex);
    free(j);
    /* the empty pack */
    j = canon("{}", id);
    CHECK_STR(j, "{\"textures\":{},\"models\":{}}");
    ug_sha256_hex(j, strlen(j), hex);
    CHECK_STR(id, hex);
    free(j);
    j = canon(" {\"textures\" : { } , \"models\":{}}\r\n", NULL);
    CHECK_STR(j, "{\"textures\":{},\"models\":{}}");
    free(j);
}

static void test_same_id(void)
{
    /* key order, whitespace, defaults spelled out or not, 1 vs 1.0 vs 1e0 */
    static const char *const same[] = {
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" B "\"},\"models\":{\"bush\":{\"file\":\"" C "\"}}}",
        "{\"models\":{\"bush\":{\"file\":\"" C "\",\"up\":\"z\",\"scale\":1}},\"textures\":{\"rock\":\"" B
        "\",\"moss\":\"" A "\"}}",
        "  {  \"textures\" :\n{\t\"rock\" : \"" B "\" , \"moss\":\"" A "\" } ,\n \"models\" : { \"bush\" : "
        "{ \"scale\" : 1.0 , \"file\" : \"" C "\" } } }  ",
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" B "\"},\"models\":{\"bush\":{\"file\":\"" C
        "\",\"scale\":1e0,\"up\":\"z\"}}}",
    };
    char first[65] = "", id[65];
    for (size_t i = 0; i < sizeof same / sizeof same[0]; i++) {
        char *j = canon(same[i], id);
        CHECK_MSG(j != NULL, "variant %zu", i);
        if (i == 0) memcpy(first, id, 65);
        CHECK_MSG(!strcmp(id, first), "variant %zu: %s != %s", i, id, first);
        free(j);
    }
    /* and what changes the id: a scale, the axis, a file, a slot */
    static const char *const other[] = {
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" B "\"},\"models\":{\"bush\":{\"file\":\"" C "\",\"scale\":2}}}",
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" B "\"},\"models\":{\"bush\":{\"file\":\"" C "\",\"up\":\"y\"}}}",
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" A "\"},\"models\":{\"bush\":{\"file\":\"" C "\"}}}",
        "{\"textures\":{\"moss\":\"" A "\",\"soil\":\"" B "\"},\"models\":{\"bush\":{\"file\":\"" C "\"}}}",
        "{\"textures\":{\"moss\":\"" A "\",\"rock\":\"" B "\"},\"models\":{\"shrub\":{\"file\":\"" C "\"}}}",
    };
    for (size_t i = 0; i < sizeof other / sizeof other[0]; i++) {
        char *j = canon(other[i], id);
        CHECK(j != NULL);
        CHECK_MSG(strcmp(id, first), "other %zu has the same id", i);
        free(j);
    }
}

static void test_round_trip(void)
{
    ur_pack p;
    ur_pack_init(&p);
    CHECK(ur_pack_is_empty(&p));
    memcpy(p.texture[2], B, 65);
    memcpy(p.model[3].file, A, 65);
    p.model[3].up_y = 1;
    p.model[3].scale = 0.0254f;   /* inches */
    CHECK(!ur_pack_is_empty(&p));
    char *j = ur_pack_to_json(&p);
    CHECK(j && strstr(j, "\"scale\":0.0254}"));
    ur_pack q;
    char err[UG_ERR_SIZE] = "";
    CHECK_MSG(j && ur_pack_parse(j, strlen(j), &q, err) == UG_OK, "%s", err);
    CHECK(!memcmp(&p, &q, sizeof p));
    char *k = ur_pack_to_json(&q);
    CHECK_STR(k, j);
    free(j);
    free(k);
    /* an invalid pack has no canonical form and no id */
    p.model[3].scale = 0.0f;
    char id[65] = "x";
    CHECK(ur_pack_to_json(&p) == NULL && ur_pack_id(&p, id) == -1 && id[0] == 0);
    CHECK(ur_pack_validate(&p, err) == UG_ERR_INVALID && strstr(err, "models.tree.scale"));
    /* names and indices */
    CHECK_STR(ur_pack_texture_name(4), "leaf_bush");
    CHECK_STR(ur_pack_model_name(3), "tree");
    CHECK(ur_pack_texture_index("leaf_shrub") == 5 && ur_pack_model_index("sapling") == 0);
    CHECK(ur_pack_texture_index("tree") == -1 && ur_pack_texture_name(6) == NULL);
    CHECK(ur_pack_texture_needs_alpha(4) && ur_pack_texture_needs_alpha(5) && !ur_pack_texture_needs_alpha(3));
    CHECK(ur_pack_is_id(A) && !ur_pack_is_id("AAAA") && !ur_pack_is_id(A "0") && !ur_pack_is_id(NULL));
}

static void test_errors(void)
{
    static const struct { const char *json, *want; ug_status st; } bad[] = {
        {"[]", "expected a JSON object at the top level", UG_ERR_INVALID},
        {"{\"texture\":{}}", "texture: unknown key", UG_ERR_INVALID},
        {"{\"textures\":{\"mos\":\"" A "\"}}", "textures.mos: unknown texture slot", UG_ERR_INVALID},
        {"{\"models\":{\"trees\":{\"file\":\"" A "\"}}}", "models.trees: unknown model slot", UG_ERR_INVALID},
        {"{\"textures\":[]}", "textures: expected an object, got an array", UG_ERR_INVALID},
        {"{\"textures\":{\"moss\":1}}", "textures.moss: expected a file id", UG_ERR_INVALID},
        {"{\"textures\":{\"moss\":\"AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA\"}}",
         "64 lowercase hex", UG_ERR_INVALID},
        {"{\"textures\":{\"moss\":\"" A "0\"}}", "textures.moss: expected a file id", UG_ERR_INVALID},
        {"{\"textures\":{\"moss\":\"abc\"}}", "got \"abc\"", UG_ERR_INVALID},
        {"{\"textures\":{\"moss\":\"" A "\",\"moss\":\"" B "\"}}", "textures.moss: duplicate key", UG_ERR_INVALID},
        {"{\"models\":{},\"models\":{}}", "models: duplicate key", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":\"" A "\"}}", "models.tree: expected an object, got a string", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{}}}", "models.tree.file: missing", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"up\":\"x\"}}}", "models.tree.up: expected \"y\" or \"z\", got \"x\"",
         UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"up\":1}}}", "models.tree.up: expected", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"scale\":0}}}", "models.tree.scale: expected a number in [0.0001, 10000], got 0",
         UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"scale\":-1}}}", "models.tree.scale", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"scale\":1e300}}}", "models.tree.scale", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"scale\":\"1\"}}}", "got a string", UG_ERR_INVALID},
        {"{\"models\":{\"tree\":{\"file\":\"" A "\",\"colour\":1}}}", "models.tree.colour: unknown key", UG_ERR_INVALID},
        {"{\"textures\":{}} x", "trailing data at offset 16", UG_ERR_FORMAT},
        {"{\"textures\":", "invalid JSON", UG_ERR_FORMAT},
        {"", "invalid JSON", UG_ERR_FORMAT},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        ur_pack p;
        char err[UG_ERR_SIZE] = "";
        ug_status st = ur_pack_parse(bad[i].json, strlen(bad[i].json), &p, err);
        CHECK_MSG(st == bad[i].st && strstr(err, bad[i].want), "case %zu: %d \"%s\" (want \"%s\")", i, (int)st, err,
                  bad[i].want);
        CHECK(ur_pack_is_empty(&p));
    }
    ur_pack p;
    char err[UG_ERR_SIZE] = "";
    CHECK(ur_pack_parse("{}\0{}", 5, &p, err) == UG_ERR_FORMAT && strstr(err, "NUL byte at offset 2"));
    size_t n = UR_PACK_MAX_BYTES + 1;
    char *big = malloc(n);
    memset(big, ' ', n);
    big[0] = '{';
    big[n - 1] = '}';
    CHECK(ur_pack_parse(big, n, &p, err) == UG_ERR_LIMIT && strstr(err, "16384"));
    CHECK(ur_pack_parse(big, n - 1, &p, err) == UG_ERR_FORMAT);   /* under the limit: just not closed */
    free(big);
    CHECK(ur_pack_parse(NULL, 3, &p, err) == UG_ERR_INVALID);
    CHECK(ur_pack_parse("{}", 2, NULL, err) == UG_ERR_INVALID);
}

int main(void)
{
    RUN(test_canonical_bytes);
    RUN(test_same_id);
    RUN(test_round_trip);
    RUN(test_errors);
    return REPORT();
}
