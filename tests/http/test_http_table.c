/* test_http_table.c - the HTTP layer serves whatever route table it is
 * given: a throw-away table (no edits anywhere else) on a real daemon on a
 * free loopback port, driven with libcurl. Method sets, the token, body
 * limits, unknown query keys, captures, trailing slashes, HEAD, OPTIONS,
 * suspension and the on_done hook all come from the rows. Also the pattern
 * matcher on its own. */
#include <curl/curl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "http.h"
#include "http_reply.h"
#include "http_route.h"

static int failures;
#define CHECK(c, ...)                                                                          \
    do {                                                                                       \
        if (!(c)) {                                                                            \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #c);                       \
            fprintf(stderr, __VA_ARGS__);                                                      \
            fputc('\n', stderr);                                                               \
            failures++;                                                                        \
        }                                                                                      \
    } while (0)

/* ---- handlers of the throw-away table */

static http_outcome h_echo(http_req *r)
{
    char buf[512];
    const char *a = http_query(r, "a");
    snprintf(buf, sizeof buf, "x=%s a=%s arg=%s", http_param(r, "x") ? http_param(r, "x") : "-",
             a ? a : "-", (const char *)http_route_arg(r));
    return http_reply(r, 200, &(http_body){.type = "text/plain", .data = buf, .len = strlen(buf),
                                           .mem = HTTP_MEM_COPY});
}

static http_outcome h_post(http_req *r)
{
    size_t len;
    const uint8_t *b = http_request_body(r, &len);
    char buf[64];
    snprintf(buf, sizeof buf, "got %zu: %.*s", len, (int)len, (const char *)b);
    return http_reply(r, 201, &(http_body){.type = "text/plain", .data = buf, .len = strlen(buf),
                                           .mem = HTTP_MEM_COPY});
}

static http_outcome h_file(http_req *r)
{
    return http_reply_error(r, 418, "teapot", "name=%s", http_param(r, "name"));
}

static http_outcome h_rest(http_req *r)
{
    const char *p = http_param(r, "rest");
    return http_reply(r, 200, &(http_body){.type = "text/plain", .data = p, .len = strlen(p),
                                           .mem = HTTP_MEM_COPY});
}

/* suspends; a thread resumes it 50 ms later */
static void *resumer(void *arg)
{
    struct timespec ts = {0, 50 * 1000 * 1000};
    nanosleep(&ts, NULL);
    http_resume(arg);
    return NULL;
}

static http_outcome h_resumed(http_req *r)
{
    const char *s = http_state(r);
    return http_reply(r, 200, &(http_body){.type = "text/plain", .data = s, .len = strlen(s),
                                           .mem = HTTP_MEM_COPY});
}

static void state_free(void *p)
{
    free(p);
}

static http_outcome h_slow(http_req *r)
{
    http_set_state(r, strdup("resumed"), state_free);
    http_outcome o = http_suspend(r, h_resumed);
    pthread_t t;
    pthread_create(&t, NULL, resumer, r);
    pthread_detach(t);
    return o;
}

static const char *const q_a[] = {"a", NULL};

static const http_route routes[] = {
    {HTTP_GET, "/t/{x}", h_echo, "t", q_a, 0, 0, "get-row", "echo"},
    {HTTP_POST, "/t/{x}", h_post, "t", NULL, 16, 1, NULL, "post, token, 16 bytes"},
    {HTTP_GET, "/f/{name}.bin", h_file, "f", NULL, 0, 0, NULL, "capture with extension"},
    {HTTP_GET, "/r/{rest+}", h_rest, "r", NULL, 0, 0, NULL, "rest of the path"},
    {HTTP_GET, "/slow", h_slow, "slow", NULL, 0, 0, NULL, "suspends"},
};

static atomic_int done_count, done_unmatched;
static void on_done(void *app, const http_route *route, unsigned status, double seconds)
{
    (void)app;
    (void)status;
    (void)seconds;
    atomic_fetch_add(&done_count, 1);
    if (!route)
        atomic_fetch_add(&done_unmatched, 1);
}

/* ---- a request with libcurl */

typedef struct resp {
    long status;
    char body[2048];
    size_t len;
    char headers[4096];
    size_t hlen;
} resp;

static size_t on_body(char *p, size_t sz, size_t n, void *u)
{
    resp *r = u;
    size_t k = sz * n;
    if (r->len + k < sizeof r->body) {
        memcpy(r->body + r->len, p, k);
        r->len += k;
        r->body[r->len] = 0;
    }
    return k;
}

static size_t on_header(char *p, size_t sz, size_t n, void *u)
{
    resp *r = u;
    size_t k = sz * n;
    if (r->hlen + k < sizeof r->headers) {
        memcpy(r->headers + r->hlen, p, k);
        r->hlen += k;
        r->headers[r->hlen] = 0;
    }
    return k;
}

static resp req(int port, const char *method, const char *path, const char *auth, const char *body)
{
    resp r;
    memset(&r, 0, sizeof r);
    CURL *c = curl_easy_init();
    char url[512];
    snprintf(url, sizeof url, "http://127.0.0.1:%d%s", port, path);
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    if (!strcmp(method, "HEAD"))
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    struct curl_slist *h = NULL;
    if (auth)
        h = curl_slist_append(h, auth);
    h = curl_slist_append(h, "Expect:");
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE, (long)strlen(body));
    }
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &r);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, &r);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 20L);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r.status);
    curl_slist_free_all(h);
    curl_easy_cleanup(c);
    return r;
}

static int has(const char *hay, const char *needle)
{
    return hay && strstr(hay, needle) != NULL;
}

/* ---- the matcher alone */

static void test_matcher(void)
{
    CHECK(http_pattern_valid("/"), "root");
    CHECK(http_pattern_valid("/a/{b}/c/{d}.bin"), "captures");
    CHECK(http_pattern_valid("/a/{rest+}"), "rest");
    CHECK(!http_pattern_valid("/a/{rest+}/b"), "rest not last");
    CHECK(!http_pattern_valid("a/b"), "relative");
    CHECK(!http_pattern_valid("/a//b"), "empty segment");
    CHECK(!http_pattern_valid("/a/{}"), "empty name");
    CHECK(!http_pattern_valid("/a/{b}x"), "suffix without a dot");
    for (size_t i = 0; i < sizeof routes / sizeof routes[0]; i++)
        CHECK(http_pattern_valid(routes[i].pattern), "%s", routes[i].pattern);

    static const struct {
        const char *target;
        unsigned method;
        int row;          /* expected row, -1 none */
        unsigned allowed; /* expected union */
    } cases[] = {
        {"/t/abc", HTTP_GET, 0, HTTP_GET | HTTP_HEAD | HTTP_POST},
        {"/t/abc", HTTP_HEAD, 0, HTTP_GET | HTTP_HEAD | HTTP_POST},
        {"/t/abc", HTTP_POST, 1, HTTP_GET | HTTP_HEAD | HTTP_POST},
        {"/t/abc", HTTP_OTHER, -1, HTTP_GET | HTTP_HEAD | HTTP_POST},
        {"/t/abc/", HTTP_GET, -1, 0},
        {"/t", HTTP_GET, -1, 0},
        {"/t/a/b", HTTP_GET, -1, 0},
        {"/f/x.bin", HTTP_GET, 2, HTTP_GET | HTTP_HEAD},
        {"/f/.bin", HTTP_GET, -1, 0},
        {"/f/x.binx", HTTP_GET, -1, 0},
        {"/r/a/b/c", HTTP_GET, 3, HTTP_GET | HTTP_HEAD},
        {"/r", HTTP_GET, -1, 0},
        {"/", HTTP_GET, -1, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        http_target t;
        memset(&t, 0, sizeof t);
        const char *code, *why;
        CHECK(http_parse_target(cases[i].target, &t, &code, &why) == 0, "%s parses", cases[i].target);
        http_match m;
        unsigned allowed = 0;
        const http_route *rt =
            http_route_find(routes, sizeof routes / sizeof routes[0], &t, cases[i].method, &m, &allowed);
        int row = rt ? (int)(rt - routes) : -1;
        CHECK(row == cases[i].row, "%s: row %d, expected %d", cases[i].target, row, cases[i].row);
        CHECK(allowed == cases[i].allowed, "%s: allowed %#x, expected %#x", cases[i].target, allowed,
              cases[i].allowed);
        if (row == 3)
            CHECK(!strcmp(http_match_get(&m, "rest"), "a/b/c"), "rest capture");
        if (row == 2)
            CHECK(!strcmp(http_match_get(&m, "name"), "x"), "capture before .bin");
        http_match_free(&m);
        http_target_free(&t);
    }
    char allow[64];
    http_allow_text(HTTP_GET | HTTP_POST, allow, sizeof allow);
    CHECK(!strcmp(allow, "GET, HEAD, POST, OPTIONS"), "%s", allow);
}

int main(void)
{
    test_matcher();
    curl_global_init(CURL_GLOBAL_DEFAULT);
    char err[256] = "";
    int port = 0;
    http_desc d = {
        .host = "127.0.0.1", .port = 0, .threads = 2, .connection_timeout = 10, .max_connections = 64,
        .connection_memory = 64 << 10, .token = "s3cret", .routes = routes,
        .nroutes = sizeof routes / sizeof routes[0], .on_done = on_done,
    };
    http_server *s = http_start(&d, &port, err);
    CHECK(s != NULL, "start: %s", err);
    if (!s)
        return 1;

    resp r = req(port, "GET", "/t/abc?a=1", NULL, NULL);
    CHECK(r.status == 200 && !strcmp(r.body, "x=abc a=1 arg=get-row"), "echo: %ld %s", r.status, r.body);
    CHECK(has(r.headers, "Access-Control-Allow-Origin: *"), "CORS on every answer");
    r = req(port, "GET", "/t/abc?b=1", NULL, NULL);
    CHECK(r.status == 400 && has(r.body, "\"unknown_parameter\"") && has(r.body, "allowed: a"),
          "unknown query key from the row: %ld %s", r.status, r.body);
    r = req(port, "GET", "/t/abc?a=1&a=2", NULL, NULL);
    CHECK(r.status == 400 && has(r.body, "\"bad_parameter\""), "repeated key: %ld %s", r.status, r.body);
    r = req(port, "DELETE", "/t/abc", NULL, NULL);
    CHECK(r.status == 405 && has(r.headers, "Allow: GET, HEAD, POST, OPTIONS") &&
              has(r.body, "\"method_not_allowed\""),
          "405 from the method sets: %ld %s", r.status, r.headers);
    r = req(port, "OPTIONS", "/t/abc", NULL, NULL);
    CHECK(r.status == 204 && has(r.headers, "Access-Control-Allow-Methods: GET, HEAD, POST, OPTIONS"),
          "preflight: %ld %s", r.status, r.headers);
    r = req(port, "OPTIONS", "/f/x.bin", NULL, NULL);
    CHECK(r.status == 204 && has(r.headers, "Allow: GET, HEAD, OPTIONS"), "preflight GET-only: %s", r.headers);
    r = req(port, "HEAD", "/t/abc", NULL, NULL);
    CHECK(r.status == 200 && r.len == 0 && has(r.headers, "Content-Length: 21"), "HEAD as GET: %ld %s",
          r.status, r.headers);
    r = req(port, "POST", "/t/abc", NULL, "hello");
    CHECK(r.status == 401 && has(r.headers, "WWW-Authenticate: Bearer"), "token from the row: %ld", r.status);
    r = req(port, "POST", "/t/abc", "Authorization: Bearer wrong", "hello");
    CHECK(r.status == 401, "wrong token: %ld", r.status);
    r = req(port, "POST", "/t/abc", "Authorization: Bearer s3cret", "hello");
    CHECK(r.status == 201 && !strcmp(r.body, "got 5: hello"), "post: %ld %s", r.status, r.body);
    r = req(port, "POST", "/t/abc", "Authorization: Bearer s3cret", "0123456789abcdefg");
    CHECK(r.status == 413 && has(r.body, "limit of 16 bytes"), "body limit from the row: %ld %s", r.status,
          r.body);
    r = req(port, "POST", "/t/abc", "Authorization: Bearer s3cret", "0123456789abcdef");
    CHECK(r.status == 201, "exactly the limit: %ld", r.status);
    r = req(port, "GET", "/t/abc/", NULL, NULL);
    CHECK(r.status == 404 && has(r.body, "\"not_found\""), "trailing slash: %ld", r.status);
    r = req(port, "GET", "/nowhere", NULL, NULL);
    CHECK(r.status == 404 && has(r.headers, "application/json"), "no row: %ld", r.status);
    r = req(port, "GET", "/t/a%2Fb", NULL, NULL);
    CHECK(r.status == 400 && has(r.body, "\"bad_path\""), "encoded slash: %ld %s", r.status, r.body);
    r = req(port, "GET", "/f/x.bin", NULL, NULL);
    CHECK(r.status == 418 && has(r.body, "name=x") && has(r.body, "\"teapot\""), "capture: %ld %s", r.status,
          r.body);
    r = req(port, "GET", "/r/a/b%20c/d", NULL, NULL);
    CHECK(r.status == 200 && !strcmp(r.body, "a/b c/d"), "rest: %ld %s", r.status, r.body);
    r = req(port, "GET", "/slow", NULL, NULL);
    CHECK(r.status == 200 && !strcmp(r.body, "resumed"), "suspend/resume: %ld %s", r.status, r.body);

    http_quiesce(s, 2);
    http_stop(s);
    CHECK(atomic_load(&done_count) == 18, "on_done per request: %d", atomic_load(&done_count));
    CHECK(atomic_load(&done_unmatched) == 4, "requests no row matched: %d", atomic_load(&done_unmatched));
    curl_global_cleanup();
    if (failures)
        fprintf(stderr, "%d failure(s)\n", failures);
    else
        printf("ok - the HTTP layer serves a throw-away route table\n");
    return failures != 0;
}
