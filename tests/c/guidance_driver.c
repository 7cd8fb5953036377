/* quadmpc: host test driver for the generated NLGL guidance of one precision
 * (tests/test_guidance.py). Build with -DDRV_PREFIX=qmpc_f32_ or qmpc_f64_ and
 * -DDRV_HEADER='"qmpc_f32_guidance.h"'.
 *
 * Reads whitespace-separated commands from stdin, one per line:
 *   path KIND ox oy oz dx dy dz length radius clockwise amplitude wavelength closed count
 *        x0 y0 z0 x1 y1 z1 ...        (count points follow)
 *   nullpoints                         set path.points = NULL (count kept)
 *   check                              -> check RC NAME
 *   init px py pz                      -> init RC SAME s progress lap done segment
 *   update px py pz L                  -> update RC SAME mode vtp[3] nearest[3] cross progress
 *                                          s lap done segment jump
 *   garble                             fill the guidance state with 0xA5 bytes
 *   nulls px py pz L                   -> nulls rc(g) rc(path) rc(pos) rc(out) rc(init g) ...
 *   name CODE                          -> name CODE NAME
 * SAME is 1 when the bytes of the guidance state and of the output struct are
 * identical before and after the call (the output struct is pre-filled with 0x5A).
 * Reals are printed with %.17g.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include DRV_HEADER

#define DRV_CAT(a, b) a##b
#define DRV_XCAT(a, b) DRV_CAT(a, b)
#define G(name) DRV_XCAT(DRV_PREFIX, name)

static G(real) rd(double x) { return (G(real))x; }

static void pr(double x) { printf(" %.17g", x); }

static int read_d(double *x) { return scanf("%lf", x) == 1; }

static void print_state(const G(guidance_t) *g)
{
    pr((double)g->s);
    pr((double)g->progress);
    printf(" %ld %d %d", (long)g->lap, (int)g->done, (int)g->segment);
}

int main(void)
{
    char cmd[64];
    G(path_t) path;
    G(guidance_t) g;
    G(real) (*pts)[3] = NULL;
    memset(&path, 0, sizeof path);
    memset(&g, 0, sizeof g);
    while (scanf("%63s", cmd) == 1) {
        if (strcmp(cmd, "path") == 0) {
            double f[13];
            int i, j, kind, cw, closed, count;
            for (i = 0; i < 13; ++i) {
                if (!read_d(&f[i])) {
                    return 2;
                }
            }
            kind = (int)f[0];
            cw = (int)f[9];
            closed = (int)f[12];
            if (scanf("%d", &count) != 1) {
                return 2;
            }
            free(pts);
            pts = NULL;
            if (count > 0) {
                pts = malloc(sizeof(*pts) * (size_t)count);
                if (pts == NULL) {
                    return 3;
                }
                for (i = 0; i < count; ++i) {
                    for (j = 0; j < 3; ++j) {
                        double x;
                        if (!read_d(&x)) {
                            return 2;
                        }
                        pts[i][j] = rd(x);
                    }
                }
            }
            memset(&path, 0, sizeof path);
            path.kind = kind;
            for (j = 0; j < 3; ++j) {
                path.origin[j] = rd(f[1 + j]);
                path.direction[j] = rd(f[4 + j]);
            }
            path.length = rd(f[7]);
            path.radius = rd(f[8]);
            path.clockwise = cw;
            path.amplitude = rd(f[10]);
            path.wavelength = rd(f[11]);
            path.closed = closed;
            path.count = count;
            path.points = (const G(real)(*)[3])pts;
        } else if (strcmp(cmd, "nullpoints") == 0) {
            path.points = NULL;
        } else if (strcmp(cmd, "check") == 0) {
            int rc = (int)G(path_check)(&path);
            printf("check %d %s\n", rc, qmpc_error_name(rc));
        } else if (strcmp(cmd, "name") == 0) {
            int code;
            if (scanf("%d", &code) != 1) {
                return 2;
            }
            printf("name %d %s\n", code, qmpc_error_name(code));
        } else if (strcmp(cmd, "garble") == 0) {
            memset(&g, 0xA5, sizeof g);
        } else if (strcmp(cmd, "init") == 0) {
            double p[3];
            G(real) pos[3];
            G(guidance_t) before;
            int rc, j;
            for (j = 0; j < 3; ++j) {
                if (!read_d(&p[j])) {
                    return 2;
                }
                pos[j] = rd(p[j]);
            }
            memcpy(&before, &g, sizeof g);
            rc = (int)G(guidance_init)(&g, &path, pos);
            printf("init %d %d", rc, memcmp(&before, &g, sizeof g) == 0);
            print_state(&g);
            printf("\n");
        } else if (strcmp(cmd, "update") == 0) {
            double p[4];
            G(real) pos[3];
            G(guidance_t) before;
            G(vtp_t) out, out_before;
            int rc, j, same;
            for (j = 0; j < 4; ++j) {
                if (!read_d(&p[j])) {
                    return 2;
                }
            }
            for (j = 0; j < 3; ++j) {
                pos[j] = rd(p[j]);
            }
            memset(&out, 0x5A, sizeof out);
            memcpy(&out_before, &out, sizeof out);
            memcpy(&before, &g, sizeof g);
            rc = (int)G(guidance_update)(&g, &path, pos, rd(p[3]), &out);
            same = memcmp(&before, &g, sizeof g) == 0 && memcmp(&out_before, &out, sizeof out) == 0;
            printf("update %d %d", rc, same);
            if (rc == 0) {
                printf(" %d", out.mode);
                for (j = 0; j < 3; ++j) {
                    pr((double)out.vtp[j]);
                }
                for (j = 0; j < 3; ++j) {
                    pr((double)out.nearest[j]);
                }
                pr((double)out.cross_track);
                pr((double)out.progress);
            } else {
                printf(" -1 0 0 0 0 0 0 0 0");
            }
            print_state(&g);
            printf(" %d\n", rc == 0 ? out.jump : -1);
        } else if (strcmp(cmd, "nulls") == 0) {
            double p[4];
            G(real) pos[3];
            G(vtp_t) out;
            G(guidance_t) before;
            int j;
            for (j = 0; j < 4; ++j) {
                if (!read_d(&p[j])) {
                    return 2;
                }
            }
            for (j = 0; j < 3; ++j) {
                pos[j] = rd(p[j]);
            }
            memcpy(&before, &g, sizeof g);
            printf("nulls %d %d %d %d %d %d %d %d %d\n",
                   G(guidance_update)(NULL, &path, pos, rd(p[3]), &out),
                   G(guidance_update)(&g, NULL, pos, rd(p[3]), &out),
                   G(guidance_update)(&g, &path, NULL, rd(p[3]), &out),
                   G(guidance_update)(&g, &path, pos, rd(p[3]), NULL),
                   G(guidance_init)(NULL, &path, pos), G(guidance_init)(&g, NULL, pos),
                   G(guidance_init)(&g, &path, NULL), G(path_check)(NULL),
                   memcmp(&before, &g, sizeof g) == 0);
        } else {
            fprintf(stderr, "unknown command %s\n", cmd);
            free(pts);
            return 2;
        }
        fflush(stdout);
    }
    free(pts);
    return 0;
}
