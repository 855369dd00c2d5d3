/* understory: the command-line front door. `understory COMMAND [options]`. */
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "ug.h"

static const struct {
    const char *name;
    int (*fn)(int, char **);
    const char *help;
} commands[] = {
    {"serve", cmd_serve, "run the HTTP scene service"},
    {"generate", cmd_generate, "generate a scene into a directory (manifest + blobs)"},
    {"render", cmd_render, "render a scene to a PNG through headless EGL"},
    {"bench", cmd_bench, "benchmark scene generation"},
    {"recipe", cmd_recipe, "print the default recipe (JSON) or its documentation"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: understory COMMAND [options]   (%s)\n\ncommands:\n", UG_GENERATOR_VERSION);
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].help);
    fprintf(f, "\n`understory COMMAND --help` lists a command's options.\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("%s\n", UG_GENERATOR_VERSION);
        return 0;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "understory: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    return 2;
}
