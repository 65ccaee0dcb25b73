/**
 * @file qahrs.h
 * @brief Umbrella header: the whole portable qahrs API in one include.
 *
 * Formats: see qahrs_formats.h. Errors: qahrs_error.h. Frames: earth NWU, q maps sensor to earth.
 */
#ifndef QAHRS_H
#define QAHRS_H

#include "qahrs/qahrs_version.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_formats.h"
#include "qahrs/qahrs_types.h"
#include "qahrs/qahrs_vec.h"
#include "qahrs/qahrs_units.h"
#include "qahrs/qahrs_bias.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs/qahrs_thf.h"
#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_magcal.h"
#include "qahrs/qahrs_hal.h"
#include "qahrs/qahrs_lsm9ds1.h"

#endif /* QAHRS_H */
