/** @file thf_ref_flt.h @brief Float build of the reference (thf_flt_*). */
#ifndef THF_REF_FLT_H
#define THF_REF_FLT_H
#undef THF_REAL
#undef THF_PFX
#define THF_REAL float
#define THF_PFX  thf_flt_
#include "thf_ref.h"
#undef THF_REAL
#undef THF_PFX
#endif
