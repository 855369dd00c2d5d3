/* store_dir.c - the local data-directory backend of the store (store.h).
 *
 * Layout: DATA_DIR/maps/<id>.png, DATA_DIR/recipes/<id>.json,
 * DATA_DIR/assets/files/<id> and DATA_DIR/assets/packs/<id>.json, id = 64
 * lowercase hex digits. A put writes DIR/.tmp.<id>.<pid>.<n>, fsyncs it,
 * renames it onto the final name and fsyncs the directory, so a crash at any
 * point leaves either no object or the whole object. Files named .tmp.* are
 * leftovers of a crash and are removed when the store opens (one server
 * process per data directory). Count and byte totals are kept in memory,
 * scanned at open, and checked against the quotas before anything is written.
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fs.h"
#include "store.h"
#include "ug.h"


typedef struct dir_bucket {
    char path[4096];
    size_t count;
    uint64_t bytes;
    size_t max_count;
    uint64_t max_bytes;
    size_t max_object;      /* largest object accepted / read back */
} dir_bucket;

typedef struct dir_store {
    pthread_mutex_t lock;
    dir_bucket b[SVC_BUCKET_COUNT];
    unsigned long tmp_counter;
} dir_store;

static const char *const bucket_dir[SVC_BUCKET_COUNT] = {"maps", "recipes", "assets/files", "assets/packs"};
static const char *const bucket_ext[SVC_BUCKET_COUNT] = {".png", ".json", "", ".json"};

static int valid_id(const char *id)
{
    if (!id)
        return 0;
    size_t n = 0;
    for (; id[n]; n++)
        if (!((id[n] >= '0' && id[n] <= '9') || (id[n] >= 'a' && id[n] <= 'f')))
            return 0;
    return n == 64;
}

/* "<64 hex><ext>" -> 1 */
static int object_name(const char *name, svc_bucket b)
{
    size_t n = strlen(name), el = strlen(bucket_ext[b]);
    if (n != 64 + el || strcmp(name + 64, bucket_ext[b]))
        return 0;
    char id[65];
    memcpy(id, name, 64);
    id[64] = 0;
    return valid_id(id);
}

static int mkdir_p(const char *path, char *err)
{
    char tmp[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof tmp) {
        ug_errf(err, "store: bad data directory path");
        return -1;
    }
    memcpy(tmp, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (tmp[i] == '/' || tmp[i] == 0) {
            char c = tmp[i];
            tmp[i] = 0;
            if (mkdir(tmp, 0755) != 0 && errno != EEXIST) {
                ug_errf(err, "store: cannot create %.200s: %s", tmp, strerror(errno));
                return -1;
            }
            tmp[i] = c;
        }
    }
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode)) {
        ug_errf(err, "store: %.200s is not a directory", path);
        return -1;
    }
    return 0;
}

/* Scan a bucket: remove stale temporaries, total the objects. */
static int scan_bucket(dir_bucket *bk, svc_bucket b, char *err)
{
    DIR *d = opendir(bk->path);
    if (!d) {
        ug_errf(err, "store: cannot open %.200s: %s", bk->path, strerror(errno));
        return -1;
    }
    struct dirent *e;
    int removed = 0;
    bk->count = 0;
    bk->bytes = 0;
    while ((e = readdir(d))) {
        char full[4400];
        snprintf(full, sizeof full, "%s/%s", bk->path, e->d_name);
        if (!strncmp(e->d_name, ".tmp.", 5)) {
            if (unlink(full) == 0) {
                removed++;
                fprintf(stderr, "STORE: removed stale temporary file %s\n", full);
            }
            continue;
        }
        if (!object_name(e->d_name, b))
            continue;
        struct stat st;
        if (lstat(full, &st) != 0 || !S_ISREG(st.st_mode))
            continue;
        bk->count++;
        bk->bytes += (uint64_t)st.st_size;
    }
    closedir(d);
    if (removed)
        svc_fsync_dir(bk->path);
    return 0;
}

static int dir_put(void *self, svc_bucket b, const char *id, const void *data, size_t len, char *err)
{
    dir_store *s = self;
    if ((unsigned)b >= SVC_BUCKET_COUNT || !valid_id(id)) {
        ug_errf(err, "store: invalid bucket or id");
        return SVC_STORE_IO;
    }
    dir_bucket *bk = &s->b[b];
    if (len > bk->max_object) {
        ug_errf(err, "store: object of %zu bytes exceeds the limit of %zu", len, bk->max_object);
        return SVC_STORE_FULL;
    }
    char final[4400], tmp[4500];
    snprintf(final, sizeof final, "%s/%s%s", bk->path, id, bucket_ext[b]);

    pthread_mutex_lock(&s->lock);
    struct stat st;
    if (lstat(final, &st) == 0 && S_ISREG(st.st_mode)) {
        pthread_mutex_unlock(&s->lock);
        return SVC_STORE_EXISTS;
    }
    if ((bk->max_count && bk->count + 1 > bk->max_count) ||
        (bk->max_bytes && bk->bytes + len > bk->max_bytes)) {
        ug_errf(err, "store: %s quota reached (%zu of %zu objects, %llu + %zu of %llu bytes)",
                svc_bucket_noun(b), bk->count, bk->max_count, (unsigned long long)bk->bytes, len,
                (unsigned long long)bk->max_bytes);
        pthread_mutex_unlock(&s->lock);
        return SVC_STORE_FULL;
    }
    snprintf(tmp, sizeof tmp, "%s/.tmp.%s.%ld.%lu", bk->path, id, (long)getpid(), ++s->tmp_counter);
    char e[UG_ERR_SIZE - 8];
    int rc = svc_write_file_atomic(final, tmp, data, len, 1, e, sizeof e);
    if (rc < 0) {
        int full = errno == ENOSPC || errno == EDQUOT;
        pthread_mutex_unlock(&s->lock);
        fprintf(stderr, "STORE: %s\n", e);   /* the path stays in the log */
        ug_errf(err, full ? "store: no space left on the server's disk"
                : "store: the %s could not be written (see the server log)",
                svc_bucket_noun(b));
        return full ? SVC_STORE_NOSPACE : SVC_STORE_IO;
    }
    if (rc > 0) /* The object is in place; durability of the rename is uncertain. */
        fprintf(stderr, "STORE: %s\n", e);
    bk->count++;
    bk->bytes += len;
    pthread_mutex_unlock(&s->lock);
    return SVC_STORE_OK;
}

static int dir_get(void *self, svc_bucket b, const char *id, uint8_t **data, size_t *len, char *err)
{
    dir_store *s = self;
    *data = NULL;
    *len = 0;
    if ((unsigned)b >= SVC_BUCKET_COUNT || !valid_id(id))
        return SVC_STORE_NOTFOUND;
    dir_bucket *bk = &s->b[b];
    char final[4400];
    snprintf(final, sizeof final, "%s/%s%s", bk->path, id, bucket_ext[b]);
    int fd = open(final, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) {
        if (errno == ENOENT)
            return SVC_STORE_NOTFOUND;
        fprintf(stderr, "STORE: open %s: %s\n", final, strerror(errno));
        ug_errf(err, "store: a stored object could not be read (see the server log)");
        return SVC_STORE_IO;
    }
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || (uint64_t)st.st_size > bk->max_object) {
        close(fd);
        fprintf(stderr, "STORE: %s is not a regular file within the size limit\n", final);
        ug_errf(err, "store: a stored object is unusable (see the server log)");
        return SVC_STORE_IO;
    }
    size_t n = (size_t)st.st_size;
    uint8_t *buf = malloc(n ? n : 1);
    if (!buf) {
        close(fd);
        ug_errf(err, "store: out of memory reading %zu bytes", n);
        return SVC_STORE_IO;
    }
    size_t got = 0;
    while (got < n) {
        ssize_t r = read(fd, buf + got, n - got);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            break;
        got += (size_t)r;
    }
    close(fd);
    if (got != n) {
        free(buf);
        fprintf(stderr, "STORE: short read of %s\n", final);
        ug_errf(err, "store: a stored object could not be read (see the server log)");
        return SVC_STORE_IO;
    }
    *data = buf;
    *len = n;
    return SVC_STORE_OK;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int dir_list(void *self, svc_bucket b, char ***ids, size_t *n, char *err)
{
    dir_store *s = self;
    *ids = NULL;
    *n = 0;
    if ((unsigned)b >= SVC_BUCKET_COUNT)
        return SVC_STORE_IO;
    DIR *d = opendir(s->b[b].path);
    if (!d) {
        fprintf(stderr, "STORE: cannot open %s: %s\n", s->b[b].path, strerror(errno));
        ug_errf(err, "store: the store could not be listed (see the server log)");
        return SVC_STORE_IO;
    }
    size_t cap = 0, cnt = 0;
    char **v = NULL;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!object_name(e->d_name, b))
            continue;
        if (cnt == cap) {
            size_t nc = cap ? cap * 2 : 64;
            char **nv = realloc(v, nc * sizeof *nv);
            if (!nv)
                goto oom;
            v = nv;
            cap = nc;
        }
        v[cnt] = strndup(e->d_name, 64);
        if (!v[cnt])
            goto oom;
        cnt++;
    }
    closedir(d);
    if (cnt)
        qsort(v, cnt, sizeof *v, cmp_str);
    *ids = v;
    *n = cnt;
    return SVC_STORE_OK;
oom:
    closedir(d);
    svc_store_free_list(v, cnt);
    ug_errf(err, "store: out of memory listing");
    return SVC_STORE_IO;
}

static int dir_stats(void *self, svc_bucket b, size_t *count, uint64_t *bytes, char *err)
{
    dir_store *s = self;
    (void)err;
    if ((unsigned)b >= SVC_BUCKET_COUNT)
        return SVC_STORE_IO;
    pthread_mutex_lock(&s->lock);
    if (count)
        *count = s->b[b].count;
    if (bytes)
        *bytes = s->b[b].bytes;
    pthread_mutex_unlock(&s->lock);
    return SVC_STORE_OK;
}

static void dir_close(void *self)
{
    dir_store *s = self;
    if (!s)
        return;
    pthread_mutex_destroy(&s->lock);
    free(s);
}

static const svc_store_ops dir_ops = {
    .name = "dir",
    .put = dir_put,
    .get = dir_get,
    .list = dir_list,
    .stats = dir_stats,
    .close = dir_close,
};

void *svc_store_dir_open(const svc_store_desc *desc, const svc_store_ops **ops, char *err)
{
    const char *root = desc->data_dir && desc->data_dir[0] ? desc->data_dir : "./data";
    if (!strncmp(root, "dir:", 4))
        root += 4;
    if (strlen(root) > 3000) {
        ug_errf(err, "store: data directory path too long");
        return NULL;
    }
    if (mkdir_p(root, err) != 0)
        return NULL;
    dir_store *s = calloc(1, sizeof *s);
    if (!s) {
        ug_errf(err, "store: out of memory");
        return NULL;
    }
    pthread_mutex_init(&s->lock, NULL);
    for (int b = 0; b < SVC_BUCKET_COUNT; b++) {
        dir_bucket *bk = &s->b[b];
        snprintf(bk->path, sizeof bk->path, "%s/%s", root, bucket_dir[b]);
        bk->max_count = desc->max_count[b];
        bk->max_bytes = desc->max_bytes[b];
        bk->max_object = svc_bucket_max_object((svc_bucket)b);
        if (mkdir_p(bk->path, err) != 0 || scan_bucket(bk, (svc_bucket)b, err) != 0) {
            dir_close(s);
            return NULL;
        }
    }
    *ops = &dir_ops;
    return s;
}
