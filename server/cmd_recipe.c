/* cmd_recipe.c - `understory recipe`: print the documented default recipe,
 * the field table (docs/recipe.md), or check a recipe file and print its id. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "commands.h"
#include "ug.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: understory recipe [--doc | --check FILE.json | --canonical FILE.json]\n"
            "  (no option)         print the default recipe as documented JSON\n"
            "  --doc               print the markdown table of every field (docs/recipe.md)\n"
            "  --check FILE        validate FILE and print its recipe id (SHA-256)\n"
            "  --canonical FILE    validate FILE and print its complete canonical JSON\n");
}

/* Read a whole recipe file (at most UG_RECIPE_MAX_BYTES). malloc'd. */
static char *read_recipe(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "understory recipe: cannot open %s: %s\n", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, "understory recipe: %s is not a regular file\n", path);
        fclose(f);
        return NULL;
    }
    if ((unsigned long long)st.st_size > UG_RECIPE_MAX_BYTES) {
        fprintf(stderr, "understory recipe: %s is %lld bytes, the limit is %u bytes\n", path,
                (long long)st.st_size, (unsigned)UG_RECIPE_MAX_BYTES);
        fclose(f);
        return NULL;
    }
    char *buf = malloc(UG_RECIPE_MAX_BYTES + 2);
    size_t n = buf ? fread(buf, 1, UG_RECIPE_MAX_BYTES + 1, f) : 0;
    int bad = !buf || ferror(f);
    fclose(f);
    if (bad) {
        fprintf(stderr, "understory recipe: cannot read %s\n", path);
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

int cmd_recipe(int argc, char **argv)
{
    if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        usage(stdout);
        return 0;
    }
    if (argc == 1) {
        char *j = ug_recipe_to_json(NULL, 1);
        if (!j) {
            fprintf(stderr, "understory recipe: out of memory\n");
            return 1;
        }
        fputs(j, stdout);
        free(j);
        return fflush(stdout) ? 1 : 0;
    }
    if (argc == 2 && !strcmp(argv[1], "--doc")) {
        char *md = ug_recipe_doc_markdown();
        if (!md) {
            fprintf(stderr, "understory recipe: out of memory\n");
            return 1;
        }
        fputs(md, stdout);
        free(md);
        return fflush(stdout) ? 1 : 0;
    }
    if (argc == 3 && (!strcmp(argv[1], "--check") || !strcmp(argv[1], "--canonical"))) {
        size_t len = 0;
        char *json = read_recipe(argv[2], &len);
        if (!json)
            return 1;
        ug_recipe r;
        char err[UG_ERR_SIZE] = "";
        ug_status s = ug_recipe_parse(json, len, &r, err);
        free(json);
        if (s != UG_OK) {
            fprintf(stderr, "understory recipe: %s: %s\n", argv[2], err);
            return 1;
        }
        if (!strcmp(argv[1], "--check")) {
            char id[65];
            ug_recipe_id(&r, id);
            printf("%s\n", id);
        } else {
            char *j = ug_recipe_to_json(&r, 0);
            if (!j) {
                fprintf(stderr, "understory recipe: out of memory\n");
                return 1;
            }
            printf("%s\n", j);
            free(j);
        }
        return fflush(stdout) ? 1 : 0;
    }
    usage(stderr);
    return 2;
}
