/* fs.c - atomic file writes (fs.h): used by `understory generate`,
 * `understory render --out`, the serve ready file and the data-directory
 * store, so every file the program writes appears whole or not at all. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "fs.h"

int svc_fsync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int rc = fsync(fd);
    int e = errno;
    close(fd);
    errno = e;
    return rc;
}

int svc_write_file_atomic(const char *path, const char *tmp, const void *data, size_t len, int excl, char *err,
                          size_t err_size)
{
    int fd = open(tmp, O_WRONLY | O_CREAT | O_CLOEXEC | (excl ? O_EXCL : O_TRUNC), 0644);
    if (fd < 0) {
        int e = errno;
        snprintf(err, err_size, "cannot create %.200s: %s", tmp, strerror(e));
        errno = e;
        return -1;
    }
    const char *what = "write";
    int rc;
    const unsigned char *p = data;
    size_t left = len;
    while (left) {
        ssize_t w = write(fd, p, left);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = EIO;
            goto fail;
        }
        p += w;
        left -= (size_t)w;
    }
    what = "fsync";
    if (fsync(fd) != 0)
        goto fail;
    what = "close";
    rc = close(fd);
    fd = -1;
    if (rc != 0)
        goto fail;
    if (rename(tmp, path) != 0) {
        int e = errno;
        snprintf(err, err_size, "cannot rename %.200s to %.200s: %s", tmp, path, strerror(e));
        unlink(tmp);
        errno = e;
        return -1;
    }
    /* the directory of path: up to its last '/', else "." */
    char dir[4200];
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == path)
        snprintf(dir, sizeof dir, "/");
    else if ((size_t)(slash - path) < sizeof dir)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    else {
        snprintf(err, err_size, "fsync of the directory of %.200s: path too long", path);
        return 1;
    }
    if (svc_fsync_dir(dir) != 0) {
        snprintf(err, err_size, "fsync of directory %.200s: %s", dir, strerror(errno));
        return 1;
    }
    return 0;
fail : {
    int e = errno;
    if (fd >= 0)
        close(fd);
    unlink(tmp);
    snprintf(err, err_size, "%s %.200s: %s", what, tmp, strerror(e));
    errno = e;   /* the caller tells a full disk (ENOSPC, EDQUOT) from other failures */
    return -1;
}
}
