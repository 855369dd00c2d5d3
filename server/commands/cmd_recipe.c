/* cmd_recipe.c - `understory recipe`: print the documented default recipe,
 * the field table (docs/recipe.md), or check a recipe file and print its id. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "ug.h"

static int print_owned(char *text, int newline)
{
    if (!text) {
        fprintf(stderr, "understory recipe: out of memory\n");
        return 1;
    }
    fputs(text, stdout);
    if (newline)
        fputc('\n', stdout);
    free(text);
    return fflush(stdout) ? 1 : 0;
}

int cmd_recipe(int argc, char **argv)
{
    int doc = 0;
    const char *check = NULL, *canonical = NULL;
    const cli_option opts[] = {
        {.name = "doc", .type = CLI_FLAG, .out = &doc,
         .help = "print the markdown table of every field (docs/recipe.md)"},
        {.name = "check", .type = CLI_PATH, .out = &check, .arg = "FILE",
         .help = "validate FILE and print its recipe id (SHA-256)"},
        {.name = "canonical", .type = CLI_PATH, .out = &canonical, .arg = "FILE",
         .help = "validate FILE and print its complete canonical JSON"},
    };
    const cli_command cmd = {
        "understory recipe", "[--doc | --check FILE.json | --canonical FILE.json]",
        "With no option: print the default recipe as documented JSON.", opts,
        sizeof opts / sizeof opts[0], NULL,
    };
    int pr = cli_parse(&cmd, argc, argv);
    if (pr)
        return pr == 1 ? 0 : 2;
    if (doc + !!check + !!canonical > 1) {
        fprintf(stderr, "understory recipe: --doc, --check and --canonical exclude each other\n");
        return 2;
    }
    if (doc)
        return print_owned(ug_recipe_doc_markdown(), 0);
    if (!check && !canonical)
        return print_owned(ug_recipe_to_json(NULL, 1), 0);
    const char *path = check ? check : canonical;
    size_t len = 0;
    char *json = (char *)cli_read_file("understory recipe", path, UG_RECIPE_MAX_BYTES, &len);
    if (!json)
        return 1;
    ug_recipe r;
    char err[UG_ERR_SIZE] = "";
    ug_status s = ug_recipe_parse(json, len, &r, err);
    free(json);
    if (s != UG_OK) {
        fprintf(stderr, "understory recipe: %s: %s\n", path, err);
        return 1;
    }
    if (check) {
        char id[65];
        ug_recipe_id(&r, id);
        printf("%s\n", id);
        return fflush(stdout) ? 1 : 0;
    }
    return print_owned(ug_recipe_to_json(&r, 0), 1);
}
