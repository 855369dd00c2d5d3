/* crashpoint.c - LD_PRELOAD shim for crash-point injection (tests/hostile,
 * driven by crashpoint.py), as SQLite tests its journal: the process kills
 * itself with SIGKILL at the Nth file-system call of a kind, or makes calls
 * fail with ENOSPC, so that a test can check what a crash or a full disk at
 * every point of an upload leaves behind.
 *
 * Only calls that touch CRASHPOINT_DIR count: write/pwrite/writev, fsync,
 * fdatasync and close on descriptors opened (open/openat/creat) on a path
 * under it, rename/unlink/mkdir of a path under it. Sockets, logs and
 * everything else pass through untouched.
 *
 * Environment (the shim does nothing without CRASHPOINT_DIR):
 *   CRASHPOINT_DIR    absolute path prefix (the server's data directory)
 *   CRASHPOINT_CALLS  comma list of write,fsync,close,rename,unlink,mkdir
 *                     (fdatasync counts as fsync) [all]
 *   CRASHPOINT_ARM    counting starts once a rename() onto this path has
 *                     succeeded (the server's --ready-file: the store's
 *                     start-up is done by then) [counting from the start]
 *   CRASHPOINT_AT     N >= 1: SIGKILL at the Nth counted call, before it is
 *                     made [0: never]
 *   CRASHPOINT_TORN   1: when the Nth call is a write, write the first half
 *                     of the bytes, then SIGKILL (a torn write)
 *   CRASHPOINT_LOG    file that gets one line per counted call:
 *                     "N call path-or-fd" (O_APPEND, outside CRASHPOINT_DIR)
 *   CRASHPOINT_ENOSPC control file: while it exists, counted calls of the
 *                     kinds in CRASHPOINT_FAIL fail with errno ENOSPC
 *   CRASHPOINT_FAIL   comma list of the kinds that fail [write]
 */
#define _GNU_SOURCE
#undef _FORTIFY_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

enum { K_WRITE = 1, K_FSYNC = 2, K_CLOSE = 4, K_RENAME = 8, K_UNLINK = 16, K_MKDIR = 32, K_ALL = 63 };
#define MAX_FD 65536

static const char *const kind_names[] = {"write", "fsync", "close", "rename", "unlink", "mkdir"};

static struct {
    int init;
    char dir[4096];
    size_t dir_len;
    unsigned calls;
    unsigned fail_calls;
    char arm[4096];
    long at;
    int torn;
    char log[4096];
    char enospc[4096];
} cfg;

static int armed;
static long counter;
static unsigned char tracked[MAX_FD];

static ssize_t (*real_write)(int, const void *, size_t);
static ssize_t (*real_pwrite)(int, const void *, size_t, off_t);
static ssize_t (*real_writev)(int, const struct iovec *, int);
static int (*real_fsync)(int);
static int (*real_fdatasync)(int);
static int (*real_close)(int);
static int (*real_open)(const char *, int, ...);
static int (*real_open64)(const char *, int, ...);
static int (*real_openat)(int, const char *, int, ...);
static int (*real_creat)(const char *, mode_t);
static int (*real_rename)(const char *, const char *);
static int (*real_renameat)(int, const char *, int, const char *);
static int (*real_unlink)(const char *);
static int (*real_unlinkat)(int, const char *, int);
static int (*real_mkdir)(const char *, mode_t);
static int (*real_mkdirat)(int, const char *, mode_t);

static unsigned parse_kinds(const char *s, unsigned dflt)
{
    if (!s || !*s)
        return dflt;
    unsigned k = 0;
    for (size_t i = 0; i < sizeof kind_names / sizeof kind_names[0]; i++)
        if (strstr(s, kind_names[i]))
            k |= 1u << i;
    if (strstr(s, "fdatasync"))
        k |= K_FSYNC;
    return k;
}

static void copy_env(char *dst, size_t n, const char *name)
{
    const char *v = getenv(name);
    dst[0] = 0;
    if (v && strlen(v) < n)
        memcpy(dst, v, strlen(v) + 1);
}

#define RESOLVE(name) (*(void **)&real_##name = dlsym(RTLD_NEXT, #name))

static void init(void)
{
    if (__atomic_load_n(&cfg.init, __ATOMIC_ACQUIRE))
        return;
    RESOLVE(write);
    RESOLVE(pwrite);
    RESOLVE(writev);
    RESOLVE(fsync);
    RESOLVE(fdatasync);
    RESOLVE(close);
    RESOLVE(open);
    RESOLVE(open64);
    RESOLVE(openat);
    RESOLVE(creat);
    RESOLVE(rename);
    RESOLVE(renameat);
    RESOLVE(unlink);
    RESOLVE(unlinkat);
    RESOLVE(mkdir);
    RESOLVE(mkdirat);
    copy_env(cfg.dir, sizeof cfg.dir, "CRASHPOINT_DIR");
    cfg.dir_len = strlen(cfg.dir);
    while (cfg.dir_len > 1 && cfg.dir[cfg.dir_len - 1] == '/')
        cfg.dir[--cfg.dir_len] = 0;
    cfg.calls = parse_kinds(getenv("CRASHPOINT_CALLS"), K_ALL);
    cfg.fail_calls = parse_kinds(getenv("CRASHPOINT_FAIL"), K_WRITE);
    copy_env(cfg.arm, sizeof cfg.arm, "CRASHPOINT_ARM");
    const char *at = getenv("CRASHPOINT_AT");
    cfg.at = at ? strtol(at, NULL, 10) : 0;
    const char *torn = getenv("CRASHPOINT_TORN");
    cfg.torn = torn && *torn == '1';
    copy_env(cfg.log, sizeof cfg.log, "CRASHPOINT_LOG");
    copy_env(cfg.enospc, sizeof cfg.enospc, "CRASHPOINT_ENOSPC");
    armed = cfg.arm[0] == 0;
    __atomic_store_n(&cfg.init, 1, __ATOMIC_RELEASE);
}

static int under_dir(const char *path)
{
    if (!cfg.dir_len || !path)
        return 0;
    char abs[8192];
    if (path[0] != '/') {
        if (!getcwd(abs, sizeof abs - 1))
            return 0;
        size_t n = strlen(abs);
        if (n + 1 + strlen(path) + 1 > sizeof abs)
            return 0;
        abs[n] = '/';
        memcpy(abs + n + 1, path, strlen(path) + 1);
        path = abs;
    }
    return !strncmp(path, cfg.dir, cfg.dir_len) && (path[cfg.dir_len] == '/' || path[cfg.dir_len] == 0);
}

static int fd_tracked(int fd)
{
    return fd >= 0 && fd < MAX_FD && __atomic_load_n(&tracked[fd], __ATOMIC_RELAXED);
}

static void track(int fd, int on)
{
    if (fd >= 0 && fd < MAX_FD)
        __atomic_store_n(&tracked[fd], (unsigned char)on, __ATOMIC_RELAXED);
}

static void log_call(long n, const char *what, const char *arg, int fd)
{
    if (!cfg.log[0])
        return;
    char line[4400];
    int len = arg ? snprintf(line, sizeof line, "%ld %s %s\n", n, what, arg)
                  : snprintf(line, sizeof line, "%ld %s fd=%d\n", n, what, fd);
    if (len <= 0)
        return;
    int lfd = real_open(cfg.log, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (lfd < 0)
        return;
    size_t m = (size_t)len < sizeof line ? (size_t)len : sizeof line - 1;
    ssize_t w = real_write(lfd, line, m);
    (void)w;
    real_close(lfd);
}

static int enospc_now(void)
{
    struct stat st;
    return cfg.enospc[0] && stat(cfg.enospc, &st) == 0;
}

/* A counted call of kind k: returns 1 when it must fail with ENOSPC, 2 when
 * it is the crash point (the caller decides how to die), 0 otherwise. */
static int point(unsigned k, const char *what, const char *arg, int fd)
{
    if (!armed || !(cfg.calls & k))
        return 0;
    if ((cfg.fail_calls & k) && enospc_now()) {
        log_call(0, what, arg, fd);
        return 1;
    }
    long n = __atomic_add_fetch(&counter, 1, __ATOMIC_SEQ_CST);
    log_call(n, what, arg, fd);
    return cfg.at > 0 && n == cfg.at ? 2 : 0;
}

static void die(void)
{
    kill(getpid(), SIGKILL);
    _exit(137);
}

/* ------------------------------------------------------------ opening */

static int after_open(int fd, int dirfd, const char *path)
{
    if (fd >= 0) {
        int mine = (path && path[0] == '/') || dirfd == AT_FDCWD ? under_dir(path) : fd_tracked(dirfd);
        track(fd, mine);
    }
    return fd;
}

static mode_t open_mode(int flags, va_list ap)
{
    if (flags & (O_CREAT | O_TMPFILE))
        return (mode_t)va_arg(ap, int);
    return 0;
}

int open(const char *path, int flags, ...)
{
    init();
    va_list ap;
    va_start(ap, flags);
    mode_t m = open_mode(flags, ap);
    va_end(ap);
    return after_open(real_open(path, flags, m), AT_FDCWD, path);
}

int open64(const char *path, int flags, ...)
{
    init();
    va_list ap;
    va_start(ap, flags);
    mode_t m = open_mode(flags, ap);
    va_end(ap);
    return after_open((real_open64 ? real_open64 : real_open)(path, flags, m), AT_FDCWD, path);
}

int openat(int dirfd, const char *path, int flags, ...)
{
    init();
    va_list ap;
    va_start(ap, flags);
    mode_t m = open_mode(flags, ap);
    va_end(ap);
    return after_open(real_openat(dirfd, path, flags, m), dirfd, path);
}

int openat64(int dirfd, const char *path, int flags, ...)
{
    init();
    va_list ap;
    va_start(ap, flags);
    mode_t m = open_mode(flags, ap);
    va_end(ap);
    return after_open(real_openat(dirfd, path, flags, m), dirfd, path);
}

int creat(const char *path, mode_t mode)
{
    init();
    return after_open(real_creat(path, mode), AT_FDCWD, path);
}

/* ------------------------------------------------------------ descriptors */

ssize_t write(int fd, const void *buf, size_t n)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_WRITE, "write", NULL, fd);
        if (p == 1) {
            errno = ENOSPC;
            return -1;
        }
        if (p == 2) {
            if (cfg.torn && n > 1) {
                ssize_t w = real_write(fd, buf, n / 2);
                (void)w;
            }
            die();
        }
    }
    return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void *buf, size_t n, off_t off)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_WRITE, "pwrite", NULL, fd);
        if (p == 1) {
            errno = ENOSPC;
            return -1;
        }
        if (p == 2) {
            if (cfg.torn && n > 1) {
                ssize_t w = real_pwrite(fd, buf, n / 2, off);
                (void)w;
            }
            die();
        }
    }
    return real_pwrite(fd, buf, n, off);
}

ssize_t writev(int fd, const struct iovec *iov, int cnt)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_WRITE, "writev", NULL, fd);
        if (p == 1) {
            errno = ENOSPC;
            return -1;
        }
        if (p == 2)
            die();
    }
    return real_writev(fd, iov, cnt);
}

int fsync(int fd)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_FSYNC, "fsync", NULL, fd);
        if (p == 1) {
            errno = ENOSPC;
            return -1;
        }
        if (p == 2)
            die();
    }
    return real_fsync(fd);
}

int fdatasync(int fd)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_FSYNC, "fdatasync", NULL, fd);
        if (p == 1) {
            errno = ENOSPC;
            return -1;
        }
        if (p == 2)
            die();
    }
    return real_fdatasync(fd);
}

int close(int fd)
{
    init();
    if (fd_tracked(fd)) {
        int p = point(K_CLOSE, "close", NULL, fd);
        if (p == 2)
            die();
        track(fd, 0);
        if (p == 1) {
            real_close(fd);   /* the descriptor is gone either way (close(2)) */
            errno = ENOSPC;
            return -1;
        }
    }
    return real_close(fd);
}

/* ------------------------------------------------------------ paths */

static int path_call(unsigned k, const char *what, const char *path)
{
    if (!under_dir(path))
        return 0;
    int p = point(k, what, path, -1);
    if (p == 2)
        die();
    if (p == 1) {
        errno = ENOSPC;
        return -1;
    }
    return 0;
}

static void maybe_arm(const char *newpath, int rc)
{
    if (rc == 0 && !armed && cfg.arm[0] && newpath && !strcmp(newpath, cfg.arm))
        armed = 1;
}

int rename(const char *oldpath, const char *newpath)
{
    init();
    if (path_call(K_RENAME, "rename", under_dir(newpath) ? newpath : oldpath) < 0)
        return -1;
    int rc = real_rename(oldpath, newpath);
    maybe_arm(newpath, rc);
    return rc;
}

int renameat(int olddirfd, const char *oldpath, int newdirfd, const char *newpath)
{
    init();
    if (path_call(K_RENAME, "renameat", under_dir(newpath) ? newpath : oldpath) < 0)
        return -1;
    int rc = real_renameat(olddirfd, oldpath, newdirfd, newpath);
    maybe_arm(newpath, rc);
    return rc;
}

int unlink(const char *path)
{
    init();
    if (path_call(K_UNLINK, "unlink", path) < 0)
        return -1;
    return real_unlink(path);
}

int unlinkat(int dirfd, const char *path, int flags)
{
    init();
    if (path_call(K_UNLINK, "unlinkat", path) < 0)
        return -1;
    return real_unlinkat(dirfd, path, flags);
}

int mkdir(const char *path, mode_t mode)
{
    init();
    if (path_call(K_MKDIR, "mkdir", path) < 0)
        return -1;
    return real_mkdir(path, mode);
}

int mkdirat(int dirfd, const char *path, mode_t mode)
{
    init();
    if (path_call(K_MKDIR, "mkdirat", path) < 0)
        return -1;
    return real_mkdirat(dirfd, path, mode);
}
