/* quadmpc: SINE paths (parameter u = along-track distance; arc length by
 * fixed-panel Gauss-Legendre quadrature). */
#include "qmpc_p_geometry.h"

/* phase of the sine at u: reduced before scaling so large u keeps full phase accuracy */
static qmpc_p_real sine_phase(const qmpc_p_gview_t *v, qmpc_p_real u)
{
    return QMPC_P_G_TWO_PI * (QMPC_P_FMOD(u, v->lambda) / v->lambda);
}

static qmpc_p_real sine_lat(const qmpc_p_gview_t *v, qmpc_p_real u)
{
    return v->amp * QMPC_P_SIN(sine_phase(v, u));
}

void qmpc_p_sine_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3])
{
    qmpc_p_real y = sine_lat(v, u);
    out[0] = v->o[0] + u * v->d[0] + y * v->lat[0];
    out[1] = v->o[1] + u * v->d[1] + y * v->lat[1];
    out[2] = v->o[2];
}

/* Samples of sine_f at u_j = lo + j h without one sin per sample: the phase advances by a
 * fixed delta, so (sin, cos) is rotated by (sin delta, cos delta), two multiplies and adds a
 * sample; every QMPC_P_SINE_ANCHOR samples it is re-anchored with the exact sin/cos of u_j
 * (as sine_lat computes it), which bounds the recurrence's drift to ANCHOR roundings. The
 * samples only pick brackets and candidates; every refinement evaluates sine_f exactly. */
#define QMPC_P_SINE_ANCHOR 8

typedef struct {
    qmpc_p_real lo, h, s, c, sd, cd;
    int j;
} sine_walk_t;

static void walk_anchor(const qmpc_p_gview_t *v, sine_walk_t *w)
{
    const qmpc_p_real ph = sine_phase(v, w->lo + (qmpc_p_real)w->j * w->h);
    w->s = QMPC_P_SIN(ph);
    w->c = QMPC_P_COS(ph);
}

static void walk_start(const qmpc_p_gview_t *v, sine_walk_t *w, qmpc_p_real lo, qmpc_p_real h)
{
    const qmpc_p_real delta = QMPC_P_G_TWO_PI * (h / v->lambda);
    w->lo = lo;
    w->h = h;
    w->j = 0;
    w->sd = QMPC_P_SIN(delta);
    w->cd = QMPC_P_COS(delta);
    walk_anchor(v, w);
}

/* sine_f at u_j, then step to j + 1 */
static qmpc_p_real walk_f(const qmpc_p_gview_t *v, const qmpc_p_real q[3], sine_walk_t *w)
{
    const qmpc_p_real da = q[0] - (w->lo + (qmpc_p_real)w->j * w->h);
    const qmpc_p_real dl = q[1] - v->amp * w->s;
    const qmpc_p_real s = w->s;
    ++w->j;
    if (w->j % QMPC_P_SINE_ANCHOR == 0) {
        walk_anchor(v, w);
    } else {
        w->s = s * w->cd + w->c * w->sd;
        w->c = w->c * w->cd - s * w->sd;
    }
    return da * da + dl * dl + q[2] * q[2];
}

/* vehicle in the (along, lateral, up) frame of the sine */
void qmpc_p_sine_frame(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real q[3])
{
    qmpc_p_real w[3];
    w[0] = p[0] - v->o[0];
    w[1] = p[1] - v->o[1];
    w[2] = p[2] - v->o[2];
    q[0] = v_dot(w, v->d);
    q[1] = v_dot(w, v->lat);
    q[2] = w[2];
}

/* squared distance vehicle -> c(u) */
static qmpc_p_real sine_f(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real u)
{
    qmpc_p_real da = q[0] - u;
    qmpc_p_real dl = q[1] - sine_lat(v, u);
    return da * da + dl * dl + q[2] * q[2];
}

/* half derivative of sine_f: (u - q_a) - (q_l - A sin ph) A k cos ph */
static qmpc_p_real sine_df(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real u)
{
    qmpc_p_real ph = sine_phase(v, u);
    qmpc_p_real dl = q[1] - v->amp * QMPC_P_SIN(ph);
    return (u - q[0]) - dl * v->amp * v->k * QMPC_P_COS(ph);
}

static int sine_sample_count(qmpc_p_real span, qmpc_p_real h0, int nmin)
{
    qmpc_p_real n = QMPC_P_FLOOR(span / h0) + QMPC_P_G_ONE;
    if (!(n >= (qmpc_p_real)nmin)) {
        return nmin;
    }
    if (n > (qmpc_p_real)QMPC_P_SINE_MAX_SAMPLES) {
        return QMPC_P_SINE_MAX_SAMPLES;
    }
    return (int)n;
}

/* golden-section minimisation of sign * sine_f on [lo, hi] (sign = +1 min, -1 max),
 * fixed iterations; returns the abscissa, *fout = sine_f there */
static qmpc_p_real sine_golden(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real lo,
                               qmpc_p_real hi, qmpc_p_real sign, qmpc_p_real *fout)
{
    qmpc_p_real x1 = hi - QMPC_P_G_GOLDEN * (hi - lo);
    qmpc_p_real x2 = lo + QMPC_P_G_GOLDEN * (hi - lo);
    qmpc_p_real f1 = sign * sine_f(v, q, x1);
    qmpc_p_real f2 = sign * sine_f(v, q, x2);
    int it;
    for (it = 0; it < QMPC_P_SINE_ITERS; ++it) {
        if (f1 <= f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - QMPC_P_G_GOLDEN * (hi - lo);
            f1 = sign * sine_f(v, q, x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + QMPC_P_G_GOLDEN * (hi - lo);
            f2 = sign * sine_f(v, q, x2);
        }
    }
    if (f1 <= f2) {
        *fout = sign * f1;
        return x1;
    }
    *fout = sign * f2;
    return x2;
}

static void consider(qmpc_p_real u, qmpc_p_real f, qmpc_p_real *bu, qmpc_p_real *bf)
{
    if (f < *bf || (!(f > *bf) && u < *bu)) {
        *bu = u;
        *bf = f;
    }
}

/*
 * Nearest point on [a, b] (0 <= a <= b <= length). Interior minima satisfy
 * |u - q_a| <= min(sqrt(f(clamp(q_a))), |A| k (|q_l| + |A|)), so only that
 * interval is sampled (step lambda/64, at most QMPC_P_SINE_MAX_SAMPLES);
 * the QMPC_P_SINE_MAX_REFINE lowest sampled local minima within the sampling
 * error bound of the best are refined by bisection on f' = 0 over +-1 step
 * (golden section on f if f' does not change sign there); a, b and the
 * clamped foot point are candidates too.
 */
qmpc_p_real qmpc_p_sine_nearest(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real a,
                                qmpc_p_real b)
{
    qmpc_p_real uc = r_clamp(q[0], a, b);
    qmpc_p_real bu = uc;
    qmpc_p_real bf = sine_f(v, q, uc);
    qmpc_p_real r1, r2, rad, lo, hi;
    consider(a, sine_f(v, q, a), &bu, &bf);
    consider(b, sine_f(v, q, b), &bu, &bf);
    r1 = QMPC_P_SQRT(sine_f(v, q, uc));
    r2 = v->slope * (QMPC_P_FABS(q[1]) + QMPC_P_FABS(v->amp));
    rad = r_min(r1, r2);
    lo = r_max(a, q[0] - rad);
    hi = r_min(b, q[0] + rad);
    if (hi > lo) {
        qmpc_p_real cf[QMPC_P_SINE_MAX_REFINE];
        int cj[QMPC_P_SINE_MAX_REFINE];
        int nc = 0, n, j, m;
        qmpc_p_real h, fprev, fcur, fnext, margin;
        sine_walk_t walk;
        n = sine_sample_count(hi - lo, v->lambda / QMPC_P_LIT(QMPC_P_SINE_SAMPLES_PER_WAVE), 2);
        h = (hi - lo) / (qmpc_p_real)n;
        walk_start(v, &walk, lo, h);
        fprev = QMPC_P_G_ZERO;
        fcur = walk_f(v, q, &walk);
        for (j = 0; j <= n; ++j) {
            int is_min;
            fnext = (j + 1 < n) ? walk_f(v, q, &walk)
                                : ((j + 1 == n) ? sine_f(v, q, hi) : QMPC_P_G_ZERO);
            is_min = (j == 0 || fcur <= fprev) && (j == n || fcur <= fnext);
            if (is_min && (nc < QMPC_P_SINE_MAX_REFINE || fcur < cf[nc - 1])) {
                /* insertion into the sorted list of the lowest local minima */
                int pos = (nc < QMPC_P_SINE_MAX_REFINE) ? nc : QMPC_P_SINE_MAX_REFINE - 1;
                while (pos > 0 && cf[pos - 1] > fcur) {
                    cf[pos] = cf[pos - 1];
                    cj[pos] = cj[pos - 1];
                    --pos;
                }
                cf[pos] = fcur;
                cj[pos] = j;
                if (nc < QMPC_P_SINE_MAX_REFINE) {
                    ++nc;
                }
            }
            fprev = fcur;
            fcur = fnext;
        }
        /* sampled value of a true minimum exceeds it by at most max|f''|/2 (h/2)^2;
         * margin uses 4x that */
        margin = (QMPC_P_G_ONE + v->slope * v->slope +
                  (QMPC_P_FABS(q[1]) + QMPC_P_FABS(v->amp)) * QMPC_P_FABS(v->amp) * v->k * v->k) *
                 h * h;
        for (m = 0; m < nc; ++m) {
            qmpc_p_real ul, ur, ug, fg, uj;
            if (cf[m] > cf[0] + margin) {
                break;
            }
            uj = (cj[m] == n) ? hi : lo + (qmpc_p_real)cj[m] * h;
            consider(uj, cf[m], &bu, &bf);
            ul = r_max(lo, uj - h);
            ur = r_min(hi, uj + h);
            if (sine_df(v, q, ul) < QMPC_P_G_ZERO && sine_df(v, q, ur) > QMPC_P_G_ZERO) {
                /* bracketed stationary point: bisection on f' is accurate to
                 * rounding (minimising f itself only resolves sqrt(eps)) */
                int it;
                for (it = 0; it < QMPC_P_SINE_ITERS; ++it) {
                    qmpc_p_real mid = QMPC_P_G_HALF * (ul + ur);
                    if (!(mid > ul && mid < ur)) {
                        break;   /* no real between: the rest would change nothing */
                    }
                    if (sine_df(v, q, mid) > QMPC_P_G_ZERO) {
                        ur = mid;
                    } else {
                        ul = mid;
                    }
                }
                ug = QMPC_P_G_HALF * (ul + ur);
                fg = sine_f(v, q, ug);
            } else {
                ug = sine_golden(v, q, ul, ur, QMPC_P_G_ONE, &fg);
            }
            consider(ug, fg, &bu, &bf);
        }
    }
    return bu;
}

/* bisection of the crossing f = L^2 in [lo, hi] with f(lo) <= L^2 < f(hi) */
static qmpc_p_real sine_bisect(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real L2,
                               qmpc_p_real lo, qmpc_p_real hi)
{
    int it;
    for (it = 0; it < QMPC_P_SINE_ITERS; ++it) {
        qmpc_p_real mid = QMPC_P_G_HALF * (lo + hi);
        if (!(mid > lo && mid < hi)) {
            break;       /* no real between: the rest would change nothing */
        }
        if (sine_f(v, q, mid) > L2) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return QMPC_P_G_HALF * (lo + hi);
}

/*
 * First outward crossing after u0 (f(u0) <= L^2): the path is outside the
 * sphere for u > q_a + L, so [u0, min(length, q_a + 1.01 L)] is sampled with
 * step h = min(lambda/64, L/8) (at most QMPC_P_SINE_MAX_SAMPLES) and the first
 * bracket is bisected QMPC_P_SINE_ITERS times. Between two inside samples the
 * distance is at most (d0 + d1 + V h) / 2 with V = max |c'| = sqrt(1 + slope^2);
 * when that bound reaches L, the step is searched for a brief excursion with
 * a golden-section maximisation (at most QMPC_P_SINE_MAX_REFINE per call).
 * Returns 0 when the path ends inside the sphere.
 */
int qmpc_p_sine_exit(const qmpc_p_gview_t *v, const qmpc_p_real q[3], qmpc_p_real L,
                     qmpc_p_real u0, qmpc_p_real *u_exit)
{
    qmpc_p_real L2 = L * L;
    qmpc_p_real hi = q[0] + QMPC_P_LIT(1.01) * L;
    qmpc_p_real speed = QMPC_P_SQRT(QMPC_P_G_ONE + v->slope * v->slope);
    int path_end = 0;
    int n, j, nref = 0;
    qmpc_p_real h, ulo, dlo;
    sine_walk_t walk;
    if (hi >= v->total) {
        hi = v->total;
        path_end = 1;
    }
    if (!(hi > u0)) {
        if (path_end) {
            return 0;
        }
        *u_exit = u0;
        return 1;
    }
    n = sine_sample_count(hi - u0,
                          r_min(v->lambda / QMPC_P_LIT(QMPC_P_SINE_SAMPLES_PER_WAVE),
                                L * QMPC_P_LIT(0.125)),
                          1);
    h = (hi - u0) / (qmpc_p_real)n;
    ulo = u0;
    walk_start(v, &walk, u0, h);
    dlo = QMPC_P_SQRT(walk_f(v, q, &walk));
    for (j = 1; j <= n; ++j) {
        qmpc_p_real uj = (j == n) ? hi : u0 + (qmpc_p_real)j * h;
        qmpc_p_real fj = (j == n) ? sine_f(v, q, hi) : walk_f(v, q, &walk);
        qmpc_p_real dj;
        if (fj > L2) {
            *u_exit = sine_bisect(v, q, L2, ulo, uj);
            return 1;
        }
        dj = QMPC_P_SQRT(fj);
        if (nref < QMPC_P_SINE_MAX_REFINE && QMPC_P_G_HALF * (dlo + dj + speed * (uj - ulo)) > L) {
            qmpc_p_real fm;
            qmpc_p_real um = sine_golden(v, q, ulo, uj, -QMPC_P_G_ONE, &fm);
            ++nref;
            if (fm > L2) {
                *u_exit = sine_bisect(v, q, L2, ulo, um);
                return 1;
            }
        }
        ulo = uj;
        dlo = dj;
    }
    if (path_end) {
        return 0;
    }
    *u_exit = hi; /* unreachable in exact arithmetic: f(q_a + 1.01 L) > L^2 */
    return 1;
}

static qmpc_p_real sine_g(const qmpc_p_gview_t *v, qmpc_p_real t)
{
    qmpc_p_real c = v->slope * QMPC_P_COS(v->k * t);
    return QMPC_P_SQRT(QMPC_P_G_ONE + c * c);
}

/* 8-point Gauss-Legendre of the arc-length integrand on [lo, hi] */
static const qmpc_p_real sine_gl_x[4] = {
    QMPC_P_LIT(0.18343464249564980), QMPC_P_LIT(0.52553240991632899),
    QMPC_P_LIT(0.79666647741362674), QMPC_P_LIT(0.96028985649753623)};
static const qmpc_p_real sine_gl_w[4] = {
    QMPC_P_LIT(0.36268378337836198), QMPC_P_LIT(0.31370664587788727),
    QMPC_P_LIT(0.22238103445337448), QMPC_P_LIT(0.10122853629037626)};

static qmpc_p_real sine_gl(const qmpc_p_gview_t *v, qmpc_p_real lo, qmpc_p_real hi)
{
    const qmpc_p_real *x = sine_gl_x;
    const qmpc_p_real *w = sine_gl_w;
    qmpc_p_real half = QMPC_P_G_HALF * (hi - lo);
    qmpc_p_real mid = QMPC_P_G_HALF * (hi + lo);
    qmpc_p_real acc = QMPC_P_G_ZERO;
    int i;
    for (i = 0; i < 4; ++i) {
        acc += w[i] * (sine_g(v, mid - half * x[i]) + sine_g(v, mid + half * x[i]));
    }
    return half * acc;
}

/* Prefix sums of the 8-point Gauss-Legendre panel integrals over the QMPC_P_G_ARC_PANELS
 * panels of width w that tile a quarter wave. A node of panel j sits at phase theta_j + phi_i
 * (theta_j = k j w, phi_i its offset inside a panel), so cos(theta_j + phi_i) = cos theta_j
 * cos phi_i - sin theta_j sin phi_i, with (cos, sin) theta_j rotated from panel to panel and
 * re-anchored every 4 panels: about 26 libm calls for all 128 nodes instead of one cos per
 * node (the sine's cost on the M4F was its arc length, not its search). */
#define QMPC_P_SINE_PANEL_ANCHOR 4

static void sine_panel_sums(const qmpc_p_gview_t *v, qmpc_p_real w,
                            qmpc_p_real prefix[QMPC_P_G_ARC_PANELS + 1])
{
    qmpc_p_real cphi[8], sphi[8], wgt[8], ct = QMPC_P_G_ONE, st = QMPC_P_G_ZERO, cd, sd;
    const qmpc_p_real half = QMPC_P_G_HALF * w;
    int i, j;
    for (i = 0; i < 4; ++i) {
        const qmpc_p_real lo = v->k * (half - half * sine_gl_x[i]);
        const qmpc_p_real hi = v->k * (half + half * sine_gl_x[i]);
        cphi[2 * i] = QMPC_P_COS(lo);
        sphi[2 * i] = QMPC_P_SIN(lo);
        cphi[2 * i + 1] = QMPC_P_COS(hi);
        sphi[2 * i + 1] = QMPC_P_SIN(hi);
        wgt[2 * i] = sine_gl_w[i];
        wgt[2 * i + 1] = sine_gl_w[i];
    }
    cd = QMPC_P_COS(v->k * w);
    sd = QMPC_P_SIN(v->k * w);
    prefix[0] = QMPC_P_G_ZERO;
    for (j = 0; j < QMPC_P_G_ARC_PANELS; ++j) {
        qmpc_p_real acc = QMPC_P_G_ZERO, c0;
        if (j % QMPC_P_SINE_PANEL_ANCHOR == 0) {
            const qmpc_p_real th = v->k * ((qmpc_p_real)j * w);
            ct = QMPC_P_COS(th);
            st = QMPC_P_SIN(th);
        }
        for (i = 0; i < 8; ++i) {
            const qmpc_p_real c = v->slope * (ct * cphi[i] - st * sphi[i]);
            acc += wgt[i] * QMPC_P_SQRT(QMPC_P_G_ONE + c * c);
        }
        prefix[j + 1] = prefix[j] + half * acc;
        c0 = ct;
        ct = c0 * cd - st * sd;
        st = st * cd + c0 * sd;
    }
}

void qmpc_p_sine_arc_prepare(qmpc_p_gview_t *v)
{
    sine_panel_sums(v, QMPC_P_LIT(0.25) * v->lambda / (qmpc_p_real)QMPC_P_G_ARC_PANELS,
                    v->arc_prefix);
}

/* integral of the arc-length integrand over [0, r], 0 <= r <= lambda/4: the whole panels
 * from the prefix sums, the last partial one exactly */
static qmpc_p_real sine_quarter(const qmpc_p_gview_t *v, qmpc_p_real r, qmpc_p_real w,
                                const qmpc_p_real prefix[QMPC_P_G_ARC_PANELS + 1])
{
    qmpc_p_real nf = QMPC_P_FLOOR(r / w);
    qmpc_p_real acc;
    int full;
    if (!(nf > QMPC_P_G_ZERO)) {
        nf = QMPC_P_G_ZERO;
    }
    if (nf > (qmpc_p_real)QMPC_P_G_ARC_PANELS) {
        nf = (qmpc_p_real)QMPC_P_G_ARC_PANELS;
    }
    full = (int)nf;
    acc = prefix[full];
    if (full < QMPC_P_G_ARC_PANELS && r > (qmpc_p_real)full * w) {
        acc += sine_gl(v, (qmpc_p_real)full * w, r);
    }
    return acc;
}

/* arc length from u = 0 to u (quarter-wave symmetry of the integrand) */
qmpc_p_real qmpc_p_sine_arc(const qmpc_p_gview_t *v, qmpc_p_real u)
{
    const qmpc_p_real q = QMPC_P_LIT(0.25) * v->lambda;
    const qmpc_p_real w = q / (qmpc_p_real)QMPC_P_G_ARC_PANELS;
    const qmpc_p_real *prefix = v->arc_prefix;
    qmpc_p_real r, m, sq, part;
    if (!(u > QMPC_P_G_ZERO)) {
        return QMPC_P_G_ZERO;
    }
    r = QMPC_P_FMOD(u, q);
    m = QMPC_P_FLOOR((u - r) / q + QMPC_P_G_HALF);
    sq = prefix[QMPC_P_G_ARC_PANELS];
    if (QMPC_P_FMOD(m, QMPC_P_LIT(2.0)) < QMPC_P_G_HALF) {
        part = sine_quarter(v, r, w, prefix);
    } else {
        part = sq - sine_quarter(v, q - r, w, prefix);
    }
    return m * sq + part;
}
