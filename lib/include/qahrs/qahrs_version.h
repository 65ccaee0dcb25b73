/** @file qahrs_version.h @brief Library version. */
#ifndef QAHRS_VERSION_H
#define QAHRS_VERSION_H

#define QAHRS_VERSION_MAJOR  0
#define QAHRS_VERSION_MINOR  1
#define QAHRS_VERSION_STRING "0.1.0"

/** @brief The library version as "major.minor.patch". */
const char *qahrs_version(void);

#endif
