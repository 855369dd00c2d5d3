/* fuzz_pack.c - libFuzzer target for ur_pack_parse (asset pack documents,
 * uploaded JSON; render/ur_pack.c). Properties: no crash, leak or undefined
 * behaviour; a rejected document has a message and leaves the empty pack;
 * an accepted one validates, has a canonical form (at most 2 KiB, no
 * whitespace) that parses back to the same pack and the same bytes, and an
 * id equal to the SHA-256 of those bytes. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "ur_pack.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ur_pack p;
    char err[UG_ERR_SIZE];
    err[0] = 0;
    if (ur_pack_parse((const char *)data, size, &p, err) != UG_OK) {
        if (!err[0] || !memchr(err, 0, sizeof err) || !ur_pack_is_empty(&p)) abort();
        return 0;
    }
    if (ur_pack_validate(&p, err) != UG_OK) abort();
    char *j = ur_pack_to_json(&p);
    if (!j) abort();
    size_t n = strlen(j);
    if (n > 2048 || strpbrk(j, " \t\r\n")) abort();
    ur_pack q;
    if (ur_pack_parse(j, n, &q, err) != UG_OK || memcmp(&p, &q, sizeof p)) abort();
    char *k = ur_pack_to_json(&q);
    if (!k || strcmp(j, k)) abort();
    char id[65], hex[65];
    if (ur_pack_id(&p, id) || !ur_pack_is_id(id)) abort();
    ug_sha256_hex(j, n, hex);
    if (strcmp(id, hex)) abort();
    free(j);
    free(k);
    return 0;
}
