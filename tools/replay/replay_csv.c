/* Strict CSV reader of the replay tools (see qahrs_replay.h). */
#define _POSIX_C_SOURCE 200809L /* getc_unlocked */
#include "qahrs_replay.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static void set_err(qahrs_csv_reader_t *r, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

static void set_err(qahrs_csv_reader_t *r, const char *fmt, ...)
{
    int n = snprintf(r->err, sizeof r->err, "%s:%ld: ", r->name, r->line > 0 ? r->line : 1);
    if (n < 0 || (size_t)n >= sizeof r->err)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->err + n, sizeof r->err - (size_t)n, fmt, ap);
    va_end(ap);
}

/* Reads one line into r->buf without its line end. Returns 1, 0 at EOF, -1 on error. */
static int read_line(qahrs_csv_reader_t *r)
{
    size_t n = 0;
    errno = 0;
    int c = getc_unlocked(r->f);
    if (c == EOF) {
        if (ferror(r->f)) {
            r->line++;
            set_err(r, "read error: %s", strerror(errno));
            return -1;
        }
        return 0;
    }
    r->line++;
    while (c != EOF && c != '\n') {
        if (c == '\0') {
            set_err(r, "NUL byte in line");
            return -1;
        }
        if (n >= QAHRS_CSV_MAX_LINE + 1) {
            set_err(r, "line longer than %d bytes", QAHRS_CSV_MAX_LINE);
            return -1;
        }
        r->buf[n++] = (char)c;
        c = getc_unlocked(r->f);
    }
    if (c == EOF && ferror(r->f)) {
        set_err(r, "read error: %s", strerror(errno));
        return -1;
    }
    if (n > 0 && r->buf[n - 1] == '\r')
        n--;
    if (n > QAHRS_CSV_MAX_LINE) {
        set_err(r, "line longer than %d bytes", QAHRS_CSV_MAX_LINE);
        return -1;
    }
    r->buf[n] = '\0';
    return 1;
}

static int is_skippable(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return *s == '\0' || *s == '#';
}

/* Splits r->buf in place at commas; fields[] point into the buffer. Returns the field count or
 * -1 if there are more than QAHRS_CSV_MAX_COLS fields. */
static int split(qahrs_csv_reader_t *r, char **fields)
{
    int n = 0;
    char *p = r->buf;
    for (;;) {
        if (n == QAHRS_CSV_MAX_COLS)
            return -1;
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (!c)
            break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

/* Trims blanks (and one pair of double quotes, for header names) in place. */
static char *trim(char *s, int unquote)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t'))
        s[--n] = '\0';
    if (unquote && n >= 2 && s[0] == '"' && s[n - 1] == '"') {
        s[n - 1] = '\0';
        s++;
    }
    return s;
}

static int name_eq(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

int qahrs_csv_open(qahrs_csv_reader_t *r, FILE *f, const char *name, const qahrs_csv_col_t *cols,
                   size_t ncols)
{
    memset(r, 0, sizeof *r);
    r->f = f;
    r->name = name ? name : "<input>";
    r->cols = cols;
    r->nreq = ncols;
    if (ncols > QAHRS_CSV_MAX_COLS) {
        set_err(r, "too many requested columns");
        return -1;
    }
    int rc;
    do {
        rc = read_line(r);
        if (rc < 0)
            return -1;
        if (rc == 0) {
            set_err(r, "empty input: no header line");
            return -1;
        }
        if (r->line == 1 && (unsigned char)r->buf[0] == 0xEF &&
            (unsigned char)r->buf[1] == 0xBB && (unsigned char)r->buf[2] == 0xBF)
            memmove(r->buf, r->buf + 3, strlen(r->buf + 3) + 1); /* UTF-8 byte-order mark */
    } while (is_skippable(r->buf));

    char *fields[QAHRS_CSV_MAX_COLS];
    int n = split(r, fields);
    if (n < 0) {
        set_err(r, "header has more than %d columns", QAHRS_CSV_MAX_COLS);
        return -1;
    }
    r->ncols = n;
    for (size_t i = 0; i < ncols; i++)
        r->index[i] = -1;
    for (int k = 0; k < n; k++) {
        char *h = trim(fields[k], 1);
        if (*h == '\0') {
            set_err(r, "header column %d has no name", k + 1);
            return -1;
        }
        for (size_t i = 0; i < ncols; i++) {
            if (!name_eq(h, cols[i].name))
                continue;
            if (r->index[i] >= 0) {
                set_err(r, "header names column '%s' twice", cols[i].name);
                return -1;
            }
            r->index[i] = k;
        }
    }
    char missing[QAHRS_CSV_ERR_LEN] = "";
    for (size_t i = 0; i < ncols; i++) {
        if (cols[i].required && r->index[i] < 0) {
            size_t len = strlen(missing);
            snprintf(missing + len, sizeof missing - len, "%s%s", len ? "," : "", cols[i].name);
        }
    }
    if (missing[0]) {
        set_err(r, "header lacks required column(s) %s (is this the header line?)", missing);
        return -1;
    }
    return 0;
}

int qahrs_csv_has(const qahrs_csv_reader_t *r, size_t i)
{
    return i < r->nreq && r->index[i] >= 0;
}

int qahrs_csv_next(qahrs_csv_reader_t *r, double *vals)
{
    int rc;
    do {
        rc = read_line(r);
        if (rc <= 0)
            return rc;
    } while (is_skippable(r->buf));

    char *fields[QAHRS_CSV_MAX_COLS];
    int n = split(r, fields);
    if (n != r->ncols) {
        if (n < 0)
            set_err(r, "more than %d fields (header has %d)", QAHRS_CSV_MAX_COLS, r->ncols);
        else
            set_err(r, "%d fields, header has %d", n, r->ncols);
        return -1;
    }
    for (size_t i = 0; i < r->nreq; i++) {
        if (r->index[i] < 0) {
            vals[i] = NAN;
            continue;
        }
        char *s = trim(fields[r->index[i]], 0);
        const char *cname = r->cols[i].name;
        if (*s == '\0') {
            set_err(r, "column '%s' is empty", cname);
            return -1;
        }
        if (r->cols[i].allow_nan && name_eq(s, "nan")) {
            vals[i] = NAN;
            continue;
        }
        /* Plain decimal numbers only: no hex floats, no inf/nan spellings. */
        for (const char *c = s; *c; c++) {
            if (!(isdigit((unsigned char)*c) || *c == '+' || *c == '-' || *c == '.' ||
                  *c == 'e' || *c == 'E')) {
                set_err(r, "column '%s': '%.40s' is not a finite decimal number", cname, s);
                return -1;
            }
        }
        char *end;
        errno = 0;
        double v = strtod(s, &end);
        if (end == s || *end != '\0') {
            set_err(r, "column '%s': '%.40s' is not a number", cname, s);
            return -1;
        }
        if (errno == ERANGE && (v > 1.0 || v < -1.0)) {
            set_err(r, "column '%s': '%.40s' overflows a double", cname, s);
            return -1;
        }
        if (!isfinite(v)) {
            set_err(r, "column '%s': '%.40s' is not finite", cname, s);
            return -1;
        }
        vals[i] = v;
    }
    r->rows++;
    return 1;
}
