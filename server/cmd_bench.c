/* PLACEHOLDER: replaced by the owner of this subcommand. */
#include <stdio.h>
#include "commands.h"
int cmd_bench(int argc, char **argv)
{
    (void)argc; (void)argv;
    fprintf(stderr, "understory bench: not built yet\n");
    return 1;
}
