/* Shared pieces of the C benchmark harnesses (bench_axis.c, bench_flight.c): monotonic
 * clock, timer overhead, and command-line parsing. Header-only, included once per harness. */
#ifndef QMPC_BENCH_COMMON_H
#define QMPC_BENCH_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + (int64_t)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Cost of one clock_gettime pair (median, min); the clock's resolution if asked. */
static void timer_overhead(double *median_ns, double *min_ns, double *resolution_ns)
{
    enum { NT = 20001 };
    static double d[NT];
    int i;
    for (i = 0; i < NT; ++i) {
        const int64_t a = now_ns();
        const int64_t b = now_ns();
        d[i] = (double)(b - a);
    }
    qsort(d, NT, sizeof(double), cmp_double);
    *median_ns = d[NT / 2];
    *min_ns = d[0];
    if (resolution_ns) {
        struct timespec res;
        clock_getres(CLOCK_MONOTONIC, &res);
        *resolution_ns = (double)res.tv_sec * 1e9 + (double)res.tv_nsec;
    }
}

/* Non-negative integer option value; exits with a message naming the harness and flag. */
static int parse_int(const char *prog, const char *s, const char *flag)
{
    char *end;
    const long v = strtol(s, &end, 10);
    if (*s == 0 || *end != 0 || v < 0 || v > 1000000000L) {
        fprintf(stderr, "%s: bad value for %s: %s\n", prog, flag, s);
        exit(2);
    }
    return (int)v;
}

/* "a,b,c" -> indices into tags (each at most once); returns the count, 0 if invalid. */
static int parse_tag_list(const char *list, const char *const *tags, int ntags, int *order)
{
    const char *p = list;
    int n = 0;
    while (*p) {
        const char *end = strchr(p, ',');
        const size_t len = end ? (size_t)(end - p) : strlen(p);
        int k, found = -1;
        for (k = 0; k < ntags; ++k) {
            if (strlen(tags[k]) == len && strncmp(p, tags[k], len) == 0) {
                found = k;
            }
        }
        if (found < 0 || n >= ntags) {
            return 0;
        }
        for (k = 0; k < n; ++k) {
            if (order[k] == found) {
                return 0;
            }
        }
        order[n++] = found;
        p += len;
        if (*p == ',') {
            ++p;
        }
    }
    return n;
}

#endif
