/* fuzz_recipe.c - libFuzzer target for ug_recipe_parse and its strict
 * syntax check (ug_json_check_strict). Properties: no crash or leak; what
 * the strict check accepts cJSON parses whole (the check only narrows what
 * cJSON takes); its messages are printable ASCII (they never echo input);
 * an accepted recipe validates, and its canonical JSON passes the strict
 * check and parses back to the same recipe (same bytes, same id). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "ug.h"

static void check_strict(const uint8_t *data, size_t size)
{
    char err[UG_ERR_SIZE] = "";
    if (ug_json_check_strict((const char *)data, size, err) != UG_OK) {
        if (!err[0])
            abort();
        for (const char *p = err; *p; p++)
            if ((unsigned char)*p < 0x20 || (unsigned char)*p >= 0x7f)
                abort();
        return;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts((const char *)data, size, &end, 0);
    if (!root)
        abort();
    for (const char *p = end; p < (const char *)data + size; p++)
        if (*p != ' ' && *p != '\t' && *p != '\n' && *p != '\r')
            abort();
    cJSON_Delete(root);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ug_recipe r, back;
    char err[UG_ERR_SIZE];
    err[0] = '\0';
    check_strict(data, size);
    if (ug_recipe_parse((const char *)data, size, &r, err) != UG_OK) {
        if (!err[0])
            abort();
        return 0;
    }
    if (ug_recipe_validate(&r, err) != UG_OK)
        abort();
    for (int documented = 0; documented < 2; documented++) {
        char *j = ug_recipe_to_json(&r, documented);
        if (!j)
            abort();
        if (ug_json_check_strict(j, strlen(j), err) != UG_OK)
            abort();
        if (ug_recipe_parse(j, strlen(j), &back, err) != UG_OK)
            abort();
        char *j2 = ug_recipe_to_json(&back, 0), *j1 = ug_recipe_to_json(&r, 0);
        if (!j1 || !j2 || strcmp(j1, j2))
            abort();
        free(j);
        free(j1);
        free(j2);
    }
    return 0;
}
