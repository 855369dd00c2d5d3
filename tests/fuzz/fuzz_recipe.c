/* fuzz_recipe.c - libFuzzer target for ug_recipe_parse. Properties: no crash
 * or leak; an accepted recipe validates, and its canonical JSON parses back
 * to the same recipe (same bytes, same id). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ug_recipe r, back;
    char err[UG_ERR_SIZE];
    err[0] = '\0';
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
