/*
 * ur_assetset_priv.h - what the renderer reads from an ur_assetset beyond
 * the public API: the prepared mip chains and meshes. Private to render/.
 */
#ifndef UR_ASSETSET_PRIV_H
#define UR_ASSETSET_PRIV_H

#include "ur_assetset.h"
#include "ur_mip.h"
#include "ur_models.h"

/* Texture slot i's mip chain; NULL when the slot is built-in. Borrowed for
 * the set's life. */
const ur_mips *ur_assetset_mips(const ur_assetset *s, int i);
/* Model slot k's mesh (Z up, scaled); NULL when the slot is built-in. */
const ur_mesh *ur_assetset_mesh(const ur_assetset *s, int k);

#endif
