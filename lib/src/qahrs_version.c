#include "qahrs/qahrs_version.h"

const char *qahrs_version(void)
{
    return QAHRS_VERSION_STRING;
}
