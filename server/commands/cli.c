/* cli.c - option tables parsed with getopt_long (cli.h). */
#include <errno.h>
#include <getopt.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "ug.h"

#define CLI_MAX_OPTS 64

static int parse_size(const char *s, long long lo, long long hi, uint64_t *out)
{
    if (!s || *s < '0' || *s > '9')
        return -1;
    errno = 0;
    char *end;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno)
        return -1;
    if (*end) {
        unsigned shift = 0;
        switch (*end) {
        case 'k': case 'K': shift = 10; break;
        case 'm': case 'M': shift = 20; break;
        case 'g': case 'G': shift = 30; break;
        default: return -1;
        }
        if (end[1] || v > (~0ull >> shift))
            return -1;
        v <<= shift;
    }
    if (v < (unsigned long long)lo || v > (unsigned long long)hi)
        return -1;
    *out = v;
    return 0;
}

static const char *expected(const cli_option *o, char *buf, size_t n)
{
    switch (o->type) {
    case CLI_SEED: return "a decimal integer in [0, 4294967295] (no sign or leading zeros)";
    case CLI_INT: snprintf(buf, n, "an integer in [%lld, %lld]", o->lo, o->hi); return buf;
    case CLI_SIZE: snprintf(buf, n, "a size in [%lld, %lld] (K/M/G suffix)", o->lo, o->hi); return buf;
    case CLI_FLOAT: return "a finite number";
    case CLI_VEC3: return "x,y,z (three finite numbers)";
    case CLI_CHOICE: {
        size_t k = 0;
        buf[0] = 0;
        for (const char *const *c = o->choices; c && *c; c++) {
            int w = snprintf(buf + k, k < n ? n - k : 0, "%s%s", k ? "|" : "one of ", *c);
            if (w > 0)
                k += (size_t)w;
        }
        return buf;
    }
    default: return "a non-empty value";
    }
}

static int store(const cli_option *o, const char *v)
{
    switch (o->type) {
    case CLI_FLAG: *(int *)o->out = 1; return 0;
    case CLI_STRING:
    case CLI_PATH:
        if (!v || !*v)
            return -1;
        *(const char **)o->out = v;
        return 0;
    case CLI_SEED: return ug_parse_seed(v, (uint32_t *)o->out);
    case CLI_INT: {
        int lo = (int)o->lo, hi = (int)o->hi, x;
        if (o->lo < 0) {   /* a sign: ug_parse_int takes digits only */
            if (v && v[0] == '-' && !ug_parse_int(v + 1, 0, -lo, &x)) {
                *(int *)o->out = -x;
                return 0;
            }
            lo = 0;
        }
        return ug_parse_int(v, lo, hi, (int *)o->out);
    }
    case CLI_SIZE: return parse_size(v, o->lo, o->hi, (uint64_t *)o->out);
    case CLI_FLOAT: return ug_parse_float(v, (float *)o->out);
    case CLI_VEC3: return ug_parse_vec3(v, (float *)o->out);
    case CLI_CHOICE:
        for (const char *const *c = o->choices; c && *c; c++)
            if (v && !strcmp(v, *c)) {
                *(const char **)o->out = *c;
                return 0;
            }
        return -1;
    }
    return -1;
}

/* One help line: the text (with the range before a trailing "[default]"),
 * wrapped at 79 columns under the option. */
static void help_line(FILE *f, const char *left, const cli_option *o)
{
    char text[1024], range[64] = "";
    const char *h = o->help ? o->help : "";
    if ((o->type == CLI_INT || o->type == CLI_SIZE) && o->lo < o->hi)
        snprintf(range, sizeof range, " (%lld..%lld)", o->lo, o->hi);
    const char *def = strrchr(h, '[');
    if (def && def > h && def[-1] == ' ' && h[strlen(h) - 1] == ']')
        snprintf(text, sizeof text, "%.*s%s %s", (int)(def - 1 - h), h, range, def);
    else
        snprintf(text, sizeof text, "%s%s", h, range);
    const int indent = 27, width = 79;
    fprintf(f, "  %-24s ", left);
    int col = indent;
    if ((int)strlen(left) > 24) {
        fprintf(f, "\n%*s", indent, "");
    }
    const char *p = text;
    while (*p) {
        const char *sp = strchr(p, ' ');
        int wl = sp ? (int)(sp - p) : (int)strlen(p);
        if (col > indent && col + 1 + wl > width) {
            fprintf(f, "\n%*s", indent, "");
            col = indent;
        } else if (col > indent) {
            fputc(' ', f);
            col++;
        }
        fprintf(f, "%.*s", wl, p);
        col += wl;
        p += wl;
        while (*p == ' ')
            p++;
    }
    fputc('\n', f);
}

void cli_usage(const cli_command *c, FILE *f)
{
    fprintf(f, "usage: %s %s\n", c->name, c->synopsis ? c->synopsis : "[options]");
    if (c->about)
        fprintf(f, "\n%s\n", c->about);
    fprintf(f, "\noptions:\n");
    for (size_t i = 0; i < c->nopts; i++) {
        const cli_option *o = &c->opts[i];
        char left[64];
        if (o->type == CLI_FLAG)
            snprintf(left, sizeof left, "--%s", o->name);
        else
            snprintf(left, sizeof left, "--%s %s", o->name, o->arg ? o->arg : "V");
        help_line(f, left, o);
    }
    help_line(f, "--help", &(cli_option){.help = "this text"});
}

static int usage_error(const cli_command *c)
{
    fprintf(stderr, "usage: %s %s   (see --help)\n", c->name, c->synopsis ? c->synopsis : "[options]");
    return 2;
}

int cli_parse(const cli_command *c, int argc, char **argv)
{
    struct option lo[CLI_MAX_OPTS + 2];
    int seen[CLI_MAX_OPTS] = {0};
    size_t n = c->nopts < CLI_MAX_OPTS ? c->nopts : CLI_MAX_OPTS;
    for (size_t i = 0; i < n; i++) {
        lo[i].name = c->opts[i].name;
        lo[i].has_arg = c->opts[i].type == CLI_FLAG ? no_argument : required_argument;
        lo[i].flag = NULL;
        lo[i].val = 256 + (int)i;
    }
    lo[n] = (struct option){"help", no_argument, NULL, 'h'};
    lo[n + 1] = (struct option){NULL, 0, NULL, 0};
    optind = 0;   /* glibc: full reinitialisation (commands may parse twice in tests) */
    opterr = 0;
    for (;;) {
        int li = -1;
        int ch = getopt_long(argc, argv, "+:h", lo, &li);
        if (ch == -1)
            break;
        if (ch == 'h') {
            cli_usage(c, stdout);
            return 1;
        }
        if (ch == '?' || ch == ':') {
            const char *bad = argv[optind - 1];
            if (ch == ':')
                fprintf(stderr, "%s: %s needs a value\n", c->name, bad);
            else
                fprintf(stderr, "%s: unknown argument '%s'\n", c->name, bad);
            return usage_error(c);
        }
        size_t i = (size_t)(ch - 256);
        const cli_option *o = &c->opts[i];
        if (seen[i]) {
            fprintf(stderr, "%s: --%s given twice\n", c->name, o->name);
            return usage_error(c);
        }
        seen[i] = 1;
        if (store(o, optarg) != 0) {
            char buf[256];
            fprintf(stderr, "%s: --%s: expected %s, got '%.100s'\n", c->name, o->name,
                    expected(o, buf, sizeof buf), optarg ? optarg : "");
            return usage_error(c);
        }
        if (o->given)
            *o->given = 1;
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", c->name, argv[optind]);
        return usage_error(c);
    }
    for (const char *const *req = c->required; req && *req; req++)
        for (size_t i = 0; i < n; i++)
            if (!strcmp(c->opts[i].name, *req) && !seen[i]) {
                fprintf(stderr, "%s: --%s is required\n", c->name, *req);
                return usage_error(c);
            }
    return 0;
}

uint8_t *cli_read_file(const char *prog, const char *path, size_t limit, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "%s: cannot open %s: %s\n", prog, path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, "%s: %s is not a regular file\n", prog, path);
        fclose(f);
        return NULL;
    }
    if ((unsigned long long)st.st_size > limit) {
        fprintf(stderr, "%s: %s is %lld bytes, the limit is %zu bytes\n", prog, path, (long long)st.st_size,
                limit);
        fclose(f);
        return NULL;
    }
    uint8_t *buf = malloc((size_t)st.st_size + 2);
    size_t got = buf ? fread(buf, 1, (size_t)st.st_size + 1, f) : 0;
    int bad = !buf || ferror(f);
    fclose(f);
    if (bad || got > limit) {
        fprintf(stderr, "%s: cannot read %s%s\n", prog, path, got > limit ? " (it grew past the limit)" : "");
        free(buf);
        return NULL;
    }
    buf[got] = 0;
    *len = got;
    return buf;
}
