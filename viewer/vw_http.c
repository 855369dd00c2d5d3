/* vw_http.c - blocking GET with a size limit (libcurl). See vw_http.h. */
#include "vw_http.h"

#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ug.h"

int vw_http_global_init(char *err)
{
    CURLcode rc = curl_global_init(CURL_GLOBAL_DEFAULT);
    if (rc != CURLE_OK) {
        ug_errf(err, "libcurl initialisation failed: %s", curl_easy_strerror(rc));
        return -1;
    }
    return 0;
}

void vw_http_global_cleanup(void) { curl_global_cleanup(); }

typedef struct sink {
    uint8_t *data;
    size_t len, cap, max;
    int too_big;
} sink;

static size_t sink_write(char *ptr, size_t size, size_t nmemb, void *user)
{
    sink *s = user;
    size_t n = size * nmemb;
    if (n > s->max - s->len) {  /* s->len <= s->max always */
        s->too_big = 1;
        return 0;               /* aborts the transfer (CURLE_WRITE_ERROR) */
    }
    if (s->len + n + 1 > s->cap) {
        size_t cap = s->cap ? s->cap : 4096;
        while (cap < s->len + n + 1)
            cap *= 2;
        if (cap > s->max + 1)
            cap = s->max + 1;
        uint8_t *p = realloc(s->data, cap);
        if (!p)
            return 0;
        s->data = p;
        s->cap = cap;
    }
    memcpy(s->data + s->len, ptr, n);
    s->len += n;
    return n;
}

static int on_progress(void *user, curl_off_t dltotal, curl_off_t dlnow, curl_off_t ultotal,
                       curl_off_t ulnow)
{
    (void)dltotal;
    (void)dlnow;
    (void)ultotal;
    (void)ulnow;
    const _Atomic int *cancel = user;
    return atomic_load(cancel) ? 1 : 0;  /* non-zero aborts the transfer */
}

int vw_http_error_message(const char *body, size_t len, char *out, size_t size)
{
    if (!body || !len || !size)
        return -1;
    cJSON *doc = cJSON_ParseWithLength(body, len);
    if (!doc)
        return -1;
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(doc, "error");
    const cJSON *msg = NULL;
    if (cJSON_IsString(e))
        msg = e;
    else if (cJSON_IsObject(e))
        msg = cJSON_GetObjectItemCaseSensitive(e, "message");
    if (!cJSON_IsString(msg))
        msg = cJSON_GetObjectItemCaseSensitive(doc, "message");
    int rc = -1;
    if (cJSON_IsString(msg) && msg->valuestring) {
        snprintf(out, size, "%s", msg->valuestring);
        rc = 0;
    }
    cJSON_Delete(doc);
    return rc;
}

int vw_http_escape(const char *in, char *out, size_t size)
{
    static const char hex[] = "0123456789ABCDEF";
    size_t o = 0;
    for (const unsigned char *p = (const unsigned char *)in; *p; p++) {
        int keep = (*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') ||
                   (*p >= '0' && *p <= '9') || *p == '-' || *p == '_' || *p == '.' || *p == '~';
        size_t need = keep ? 1 : 3;
        if (o + need >= size)
            return -1;
        if (keep) {
            out[o++] = (char)*p;
        } else {
            out[o++] = '%';
            out[o++] = hex[*p >> 4];
            out[o++] = hex[*p & 15];
        }
    }
    if (o >= size)
        return -1;
    out[o] = 0;
    return 0;
}

int vw_http_get(const vw_http_desc *desc, const char *url, size_t max_bytes, uint8_t **data,
                size_t *len, long *http_status, char *err)
{
    *data = NULL;
    *len = 0;
    if (http_status)
        *http_status = 0;
    long connect_ms = desc && desc->connect_timeout_ms > 0 ? desc->connect_timeout_ms : 3000;
    long total_ms = desc && desc->timeout_ms > 0 ? desc->timeout_ms : 60000;
    /* Error bodies are read up to a small limit of their own. */
    const size_t err_body_max = 64u << 10;

    CURL *c = curl_easy_init();
    if (!c) {
        ug_errf(err, "GET %s: libcurl could not create a handle", url);
        return -1;
    }
    sink s = {NULL, 0, 0, max_bytes > err_body_max ? max_bytes : err_body_max, 0};
    char cerr[CURL_ERROR_SIZE] = "";
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS, connect_ms);
    curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, total_ms);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, sink_write);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &s);
    curl_easy_setopt(c, CURLOPT_ERRORBUFFER, cerr);
    curl_easy_setopt(c, CURLOPT_PROTOCOLS_STR, "http,https");
    curl_easy_setopt(c, CURLOPT_USERAGENT, "understory-viewer/" UG_GENERATOR_VERSION);
    curl_easy_setopt(c, CURLOPT_ACCEPT_ENCODING, "");  /* gzip/deflate when offered */
    if (desc && desc->cancel) {
        curl_easy_setopt(c, CURLOPT_XFERINFOFUNCTION, on_progress);
        curl_easy_setopt(c, CURLOPT_XFERINFODATA, (void *)desc->cancel);
        curl_easy_setopt(c, CURLOPT_NOPROGRESS, 0L);
    }
    if (max_bytes <= (size_t)0x7fffffff)
        curl_easy_setopt(c, CURLOPT_MAXFILESIZE, (long)s.max);

    CURLcode rc = curl_easy_perform(c);
    long status = 0;
    curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    curl_easy_cleanup(c);
    if (http_status)
        *http_status = status;

    if (rc != CURLE_OK) {
        if (rc == CURLE_ABORTED_BY_CALLBACK)
            ug_errf(err, "GET %s: cancelled", url);
        else if (s.too_big || rc == CURLE_FILESIZE_EXCEEDED)
            ug_errf(err, "GET %s: the answer is larger than the %zu byte limit", url,
                    max_bytes);
        else
            ug_errf(err, "GET %s: %s", url, cerr[0] ? cerr : curl_easy_strerror(rc));
        free(s.data);
        return -1;
    }
    if (status < 200 || status > 299) {
        char msg[200];
        if (vw_http_error_message((const char *)s.data, s.len, msg, sizeof msg) == 0)
            ug_errf(err, "GET %s: HTTP %ld: %s", url, status, msg);
        else
            ug_errf(err, "GET %s: HTTP %ld", url, status);
        free(s.data);
        return -1;
    }
    if (s.len > max_bytes) {
        ug_errf(err, "GET %s: the answer is larger than the %zu byte limit", url,
                max_bytes);
        free(s.data);
        return -1;
    }
    if (!s.data) {  /* empty body: still hand back a NUL-terminated buffer */
        s.data = malloc(1);
        if (!s.data) {
            ug_errf(err, "GET %s: out of memory", url);
            return -1;
        }
    }
    s.data[s.len] = 0;
    *data = s.data;
    *len = s.len;
    return 0;
}
