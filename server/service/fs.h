/* fs.h - atomic file writes, for the store, the commands and the ready file. */
#ifndef SVC_FS_H
#define SVC_FS_H

#include <stddef.h>

/* Write `len` bytes to `path` atomically: create `tmp` (a temporary name in
 * the same directory as path, chosen by the caller; O_EXCL when `excl`),
 * write, fsync, close, rename onto path, then fsync the directory of path.
 * Returns 0; -1 when the file could not be put in place (err filled: the
 * step, the file and strerror; tmp removed; errno kept); 1 when it is in place but the
 * directory fsync failed (err filled: the rename may not be durable yet).
 * err holds err_size bytes, not ug_errf's UG_ERR_SIZE: a message can name
 * two paths of up to 200 characters (the CLI passes 512 bytes), and callers
 * that wrap it in a UG_ERR_SIZE message of their own pass less, leaving
 * room for their prefix. */
int svc_write_file_atomic(const char *path, const char *tmp, const void *data, size_t len, int excl, char *err,
                          size_t err_size);

/* fsync the directory `dir`. 0 or -1 (errno set). */
int svc_fsync_dir(const char *dir);

#endif
