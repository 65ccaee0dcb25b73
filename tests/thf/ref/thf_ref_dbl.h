/** @file thf_ref_dbl.h @brief Double build of the reference (thf_dbl_*). */
#ifndef THF_REF_DBL_H
#define THF_REF_DBL_H
#undef THF_REAL
#undef THF_PFX
#define THF_REAL double
#define THF_PFX  thf_dbl_
#include "thf_ref.h"
#undef THF_REAL
#undef THF_PFX
#endif
