/* cli_assets.h - the --assets option of `understory render` and
 * `understory generate --glb`: an asset pack from local files, as the server
 * would build it (ur_assetset_create, the same checks, decoding and model
 * preparation; docs/assets.md).
 *
 *   --assets PACK.json   a pack document (ur_pack_parse) naming files by id
 *   --asset-dir DIR      where those files are: every regular file of DIR
 *                        (not its subfolders) is a candidate, found by the
 *                        SHA-256 of its bytes, so any names do (bark.jpg,
 *                        or a server data directory's assets/files/<id>)
 *                        [the pack file's directory]
 */
#ifndef CLI_ASSETS_H
#define CLI_ASSETS_H

#include "ur_assetset.h"

/* The set of PACK.json (*out, release with ur_assetset_release), its model
 * warnings printed to stderr as "PROG: warning: SLOT: message". 0, or -1
 * after a message "PROG: ..." on stderr (a missing file names its slot and
 * id, a bad one the reason). */
int cli_assets_load(const char *prog, const char *pack_path, const char *dir, ur_assetset **out);

#endif
