/*
 * cli.h - the one argument parser of every `understory` command: options
 * are a table (name, type, where the value goes, range, help line), parsed
 * by getopt_long, so `--k=v` and `--k v` both work everywhere, every value
 * is checked by the same parser the server uses (ug_parse_seed, ...), and
 * `--help` is made from the same table.
 */
#ifndef CLI_H
#define CLI_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum cli_type {
    CLI_FLAG,       /* int *: set to 1 */
    CLI_STRING,     /* const char **: non-empty */
    CLI_PATH,       /* const char **: non-empty file or directory name */
    CLI_SEED,       /* uint32_t *: ug_parse_seed */
    CLI_INT,        /* int *: decimal in [lo, hi] */
    CLI_SIZE,       /* uint64_t *: decimal with an optional K/M/G suffix (powers of 1024), in [lo, hi] */
    CLI_FLOAT,      /* float *: ug_parse_float */
    CLI_VEC3,       /* float[3]: ug_parse_vec3 ("x,y,z") */
    CLI_CHOICE,     /* const char **: one of choices */
} cli_type;

typedef struct cli_option {
    const char *name;              /* long name without "--" */
    cli_type type;
    void *out;
    const char *arg;               /* the value's name in --help ("N", "FILE") */
    const char *help;              /* one line (the default in brackets) */
    long long lo, hi;              /* CLI_INT, CLI_SIZE range */
    const char *const *choices;    /* CLI_CHOICE, NULL-terminated */
    int *given;                    /* optional: 1 once the option was given */
} cli_option;

typedef struct cli_command {
    const char *name;              /* "understory render" */
    const char *synopsis;          /* after the name in the usage line */
    const char *about;             /* paragraph after the usage line, or NULL */
    const cli_option *opts;
    size_t nopts;
    const char *const *required;   /* names that must be given, NULL-terminated (or NULL) */
} cli_command;

/* Parse argv (argv[0] is the command's name). Returns 0, 1 after printing
 * --help to stdout, or 2 after printing the problem and the usage line to
 * stderr: an unknown option, a missing or malformed value, an option given
 * twice, a positional argument, a required option missing. */
int cli_parse(const cli_command *c, int argc, char **argv);
void cli_usage(const cli_command *c, FILE *f);

/* Read a whole regular file of at most `limit` bytes (malloc'd, NUL
 * appended, *len without it). NULL after a message "PROG: ..." on stderr. */
uint8_t *cli_read_file(const char *prog, const char *path, size_t limit, size_t *len);

#endif
