/* PLACEHOLDER: replaced by the owner of this subcommand. */
#include <stdio.h>
#include "commands.h"
int cmd_recipe(int argc, char **argv)
{
    (void)argc; (void)argv;
    fprintf(stderr, "understory recipe: not built yet\n");
    return 1;
}
