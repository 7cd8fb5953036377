/* quadmpc: POLYLINE paths (parameter = arc length, zero-length segments
 * skipped).
 *
 * Every search walks segments forward from qmpc_p_poly_start() and keeps its own running arc
 * length. Unprepared, the walk starts at segment 0 and the sum is built as it goes; prepared
 * (v->arc), it starts at the segment holding the search's first parameter, takes the sum from
 * the table (which qmpc_p_path_prepare() built by the same additions, so every answer is the
 * unprepared one, bit for bit) and stops after v->cap segments. */
#include "qmpc_p_geometry.h"

static inline int poly_stop(const qmpc_p_gview_t *v, int start)
{
    return (v->nseg - start > v->cap) ? start + v->cap : v->nseg;
}

void qmpc_p_poly_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3], int *seg)
{
    qmpc_p_real cum;
    int i, stop, last;
    const qmpc_p_real *a;
    const qmpc_p_real *b;
    const qmpc_p_real *end;
    if (v->closed && u >= v->total) {
        u -= v->total;
    }
    i = qmpc_p_poly_start(v, u, &cum);
    stop = poly_stop(v, i);
    last = i;
    end = v->path->points[i];
    for (; i < stop; ++i) {
        qmpc_p_real len = qmpc_p_poly_seg(v, i, &a, &b);
        qmpc_p_real t;
        if (!(len > QMPC_P_G_ZERO)) {
            continue;
        }
        if (u <= cum + len) {
            t = r_clamp(u - cum, QMPC_P_G_ZERO, len) / len;
            out[0] = a[0] + t * (b[0] - a[0]);
            out[1] = a[1] + t * (b[1] - a[1]);
            out[2] = a[2] + t * (b[2] - a[2]);
            *seg = i;
            return;
        }
        cum += len;
        last = i;
        end = b;
    }
    v_copy(end, out);
    *seg = last;
}

/* nearest point with parameter in [a, b] (0 <= a <= b <= total) */
static void poly_nearest_range(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a,
                               qmpc_p_real b, qmpc_p_real *bu, qmpc_p_real *bd2)
{
    qmpc_p_real cum;
    int i, stop, found = 0;
    const qmpc_p_real *pa;
    const qmpc_p_real *pb;
    *bu = a;
    *bd2 = QMPC_P_G_ZERO;
    i = qmpc_p_poly_start(v, a, &cum);
    for (stop = poly_stop(v, i); i < stop; ++i) {
        qmpc_p_real len = qmpc_p_poly_seg(v, i, &pa, &pb);
        qmpc_p_real c0, c1, t, d[3], x[3], w[3], d2;
        if (!(len > QMPC_P_G_ZERO)) {
            continue;
        }
        c0 = cum;
        c1 = cum + len;
        cum = c1;
        if (c1 < a) {
            continue;
        }
        if (c0 > b) {
            break;
        }
        d[0] = (pb[0] - pa[0]) / len;
        d[1] = (pb[1] - pa[1]) / len;
        d[2] = (pb[2] - pa[2]) / len;
        w[0] = p[0] - pa[0];
        w[1] = p[1] - pa[1];
        w[2] = p[2] - pa[2];
        t = r_clamp(v_dot(w, d), r_max(a - c0, QMPC_P_G_ZERO), r_min(b - c0, len));
        x[0] = pa[0] + t * d[0];
        x[1] = pa[1] + t * d[1];
        x[2] = pa[2] + t * d[2];
        d2 = v_dist2(x, p);
        if (!found || d2 < *bd2) {
            found = 1;
            *bd2 = d2;
            *bu = r_clamp(c0 + t, a, b);
        }
    }
    if (!found) {
        qmpc_p_real x[3];
        int seg;
        qmpc_p_poly_point(v, a, x, &seg);
        *bd2 = v_dist2(x, p);
    }
}

qmpc_p_real qmpc_p_poly_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a,
                                qmpc_p_real b)
{
    qmpc_p_real u1, d1, u2, d2;
    if (!v->closed || b <= v->total) {
        poly_nearest_range(v, p, a, r_min(b, v->total), &u1, &d1);
        return u1;
    }
    poly_nearest_range(v, p, a, v->total, &u1, &d1);
    poly_nearest_range(v, p, QMPC_P_G_ZERO, b - v->total, &u2, &d2);
    return (d2 < d1) ? u2 + v->total : u1;
}

/*
 * Larger root of |a + t d - p| = L on one segment (the only outward crossing, the squared
 * distance being convex along the segment): t = t_f + sqrt(L^2 - h^2), with t_f the foot of
 * p on the segment's line and h the distance to that foot. h^2 is taken from the foot point,
 * not as |a - p|^2 - t_f^2: far from a (a long segment), |a - p|^2 exceeds L^2 by so much
 * that its rounding step swamps L^2 (float32: |a - p| ~ 1e4 m gives a step of 8 m^2).
 */
static qmpc_p_real seg_exit_t(const qmpc_p_real a[3], const qmpc_p_real b[3], qmpc_p_real len,
                              const qmpc_p_real p[3], qmpc_p_real L)
{
    qmpc_p_real d[3], w[3], foot[3], tf, disc;
    d[0] = (b[0] - a[0]) / len;
    d[1] = (b[1] - a[1]) / len;
    d[2] = (b[2] - a[2]) / len;
    w[0] = p[0] - a[0];
    w[1] = p[1] - a[1];
    w[2] = p[2] - a[2];
    tf = v_dot(d, w);
    foot[0] = a[0] + tf * d[0];
    foot[1] = a[1] + tf * d[1];
    foot[2] = a[2] + tf * d[2];
    disc = L * L - v_dist2(foot, p);
    if (disc < QMPC_P_G_ZERO) {
        disc = QMPC_P_G_ZERO;
    }
    return tf + QMPC_P_SQRT(disc);
}

/*
 * Walk forward from u0 (inside the sphere). Each segment starts inside, so the
 * first segment whose exit root lies before its end holds the crossing.
 * Closed paths: second pass over [0, u0] of the next lap. 0 = none found.
 * Prepared, a pass that reaches v->cap segments without the crossing answers the end of the
 * last segment it read: a point ahead, inside the sphere (the VTP comes nearer than L, never
 * past what was searched).
 */
int qmpc_p_poly_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L,
                     qmpc_p_real u0, qmpc_p_real *u_exit)
{
    int pass, i, stop;
    int npass = v->closed ? 2 : 1;
    for (pass = 0; pass < npass; ++pass) {
        qmpc_p_real cum = QMPC_P_G_ZERO;
        i = (pass == 0) ? qmpc_p_poly_start(v, u0, &cum) : 0;
        for (stop = poly_stop(v, i); i < stop; ++i) {
            const qmpc_p_real *a;
            const qmpc_p_real *b;
            qmpc_p_real len = qmpc_p_poly_seg(v, i, &a, &b);
            qmpc_p_real c0, t0, t1, tp;
            if (!(len > QMPC_P_G_ZERO)) {
                continue;
            }
            c0 = cum;
            cum += len;
            if (pass == 0) {
                if (cum < u0) {
                    continue;
                }
                t0 = r_max(u0 - c0, QMPC_P_G_ZERO);
                t1 = len;
            } else {
                if (c0 > u0) {
                    break;
                }
                t0 = QMPC_P_G_ZERO;
                t1 = r_min(len, u0 - c0);
            }
            tp = seg_exit_t(a, b, len, p, L);
            if (tp <= t1) {
                *u_exit = (pass == 1 ? v->total : QMPC_P_G_ZERO) + c0 + r_max(tp, t0);
                return 1;
            }
        }
        if (i == stop && stop < v->nseg) {           /* the window bound, not the path end */
            *u_exit = (pass == 1) ? v->total + r_min(cum, u0) : r_max(cum, u0);
            return 1;
        }
    }
    return 0;
}

/* first farthest point in the lap ahead of u0 (vertices and u0 are candidates) */
qmpc_p_real qmpc_p_poly_farthest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real u0)
{
    qmpc_p_real x[3];
    qmpc_p_real bu = u0, bd2;
    int seg, pass, i, stop;
    qmpc_p_poly_point(v, u0, x, &seg);
    bd2 = v_dist2(x, p);
    for (pass = 0; pass < 2; ++pass) {
        qmpc_p_real cum = QMPC_P_G_ZERO;
        i = (pass == 0) ? qmpc_p_poly_start(v, u0, &cum) : 0;
        for (stop = poly_stop(v, i); i < stop; ++i) {
            const qmpc_p_real *a;
            const qmpc_p_real *b;
            qmpc_p_real len = qmpc_p_poly_seg(v, i, &a, &b);
            qmpc_p_real d2;
            if (!(len > QMPC_P_G_ZERO)) {
                continue;
            }
            cum += len;
            if (pass == 0 && !(cum > u0)) {
                continue;
            }
            if (pass == 1 && cum > u0) {
                break;
            }
            d2 = v_dist2(b, p);
            if (d2 > bd2) {
                bd2 = d2;
                bu = (pass == 1 ? v->total : QMPC_P_G_ZERO) + cum;
            }
        }
    }
    return bu;
}


qmpc_p_real qmpc_p_poly_seg(const qmpc_p_gview_t *v, int i, const qmpc_p_real **a,
                            const qmpc_p_real **b)
{
    qmpc_p_real d[3], len, end;
    *a = v->path->points[i];
    *b = poly_seg_end(v->path, i);
    if (v->arc != NULL && !(v_within(*a, v->room) && v_within(*b, v->room))) {
        /* prepared: only the segments a step reads are checked, here (with the lookahead:
         * the reach of the sphere around them) */
        if (*v->fault == 0) {
            *v->fault = (!v_finite(*a) || !v_finite(*b)) ? QMPC_ERR_PATH_NONFINITE
                        : (!v_in_range(*a) || !v_in_range(*b)) ? QMPC_ERR_PATH_RANGE
                        : QMPC_ERR_PATH_EXTENT;
        }
        return QMPC_P_G_ZERO;
    }
    if (seg_is_zero(*a, *b)) {
        len = QMPC_P_G_ZERO;
    } else {
        d[0] = (*b)[0] - (*a)[0];
        d[1] = (*b)[1] - (*a)[1];
        d[2] = (*b)[2] - (*a)[2];
        len = v_norm_scaled(d);
    }
    if (v->arc != NULL) {
        /* the table holds the sums prepare() formed by these very additions: anything but
         * equality (NaN fails both tests) is a table that no longer describes the points */
        end = v->arc[i] + len;
        if (!(end <= v->arc[i + 1] && end >= v->arc[i + 1])) {
            if (*v->fault == 0) {
                *v->fault = QMPC_ERR_PATH_ARC;
            }
            return QMPC_P_G_ZERO;
        }
    }
    return len;
}

int qmpc_p_poly_start(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real *cum)
{
    int lo = 0, hi = v->nseg - 1;
    if (v->arc == NULL) {
        *cum = QMPC_P_G_ZERO;
        return 0;
    }
    while (lo < hi) {               /* at most log2(count) + 1 rounds, whatever the table */
        int mid = lo + (hi - lo) / 2;
        if (v->arc[mid + 1] >= u) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    *cum = v->arc[lo];
    return lo;
}
