/* PLACEHOLDER: replaced by the owner of this subcommand. */
#include <stdio.h>
#include "commands.h"
int cmd_serve(int argc, char **argv)
{
    (void)argc; (void)argv;
    fprintf(stderr, "understory serve: not built yet\n");
    return 1;
}
