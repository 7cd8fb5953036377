/* quadmpc: path check, the normalised view of a checked path, and the per-kind dispatch. */
#include "qmpc_p_geometry.h"

const double qmpc_p_guidance_max_coord = QMPC_P_GUIDANCE_MAX_COORD;
const double qmpc_p_guidance_min_size = QMPC_P_GUIDANCE_MIN_SIZE;
const double qmpc_p_guidance_max_length = QMPC_P_GUIDANCE_MAX_LENGTH;
const double qmpc_p_sine_max_slope = QMPC_P_SINE_MAX_SLOPE;

/* ---- check -------------------------------------------------------------------------- */

static qmpc_error_t check_point(const qmpc_p_real a[3])
{
    if (!v_finite(a)) {
        return QMPC_ERR_PATH_NONFINITE;
    }
    if (!v_in_range(a)) {
        return QMPC_ERR_PATH_RANGE;
    }
    return QMPC_OK;
}

/* positive size: NaN -> NONFINITE, <= 0 -> err_nonpos, +Inf -> ok if allow_inf */
static qmpc_error_t check_size(qmpc_p_real x, int allow_inf, qmpc_error_t err_nonpos)
{
    if (r_isnan(x)) {
        return QMPC_ERR_PATH_NONFINITE;
    }
    if (!(x > QMPC_P_G_ZERO)) {
        return err_nonpos;
    }
    if (!QMPC_P_ISFINITE(x)) {
        return allow_inf ? QMPC_OK : QMPC_ERR_PATH_NONFINITE;
    }
    if (x < QMPC_P_G_MIN || x > QMPC_P_G_MAX) {
        return QMPC_ERR_PATH_RANGE;
    }
    return QMPC_OK;
}

static qmpc_error_t check_direction(const qmpc_p_real d[3], int horizontal)
{
    qmpc_error_t rc = check_point(d);
    if (rc != QMPC_OK) {
        return rc;
    }
    if (horizontal) {
        qmpc_p_real mh = r_max(QMPC_P_FABS(d[0]), QMPC_P_FABS(d[1]));
        if (!(mh > QMPC_P_G_ZERO)) {
            return (QMPC_P_FABS(d[2]) > QMPC_P_G_ZERO) ? QMPC_ERR_PATH_NOT_HORIZONTAL
                                                      : QMPC_ERR_PATH_DIRECTION;
        }
        if (QMPC_P_FABS(d[2]) > QMPC_P_G_HORIZ_EPS * mh) {
            return QMPC_ERR_PATH_NOT_HORIZONTAL;
        }
        return QMPC_OK;
    }
    if (!(v_norm_scaled(d) > QMPC_P_G_ZERO)) {
        return QMPC_ERR_PATH_DIRECTION;
    }
    return QMPC_OK;
}

static int poly_nseg(const qmpc_p_path_t *path)
{
    return path->closed ? path->count : path->count - 1;
}

/* What a polyline is checked for first, prepared or not: the count and the points pointer. */
static qmpc_error_t check_polyline_head(const qmpc_p_path_t *path)
{
    if (path->count < 2) {
        return QMPC_ERR_PATH_TOO_FEW_POINTS;
    }
    return (path->points == NULL) ? QMPC_ERR_PATH_POINTS_NULL : QMPC_OK;
}

/* Every point, then the total: O(count). With arc != NULL also fills arc[0 .. nseg] with the
 * running sums the guidance's walks form (the same additions in the same order). */
static qmpc_error_t check_polyline_points(const qmpc_p_path_t *path, qmpc_p_real *arc)
{
    int i, nseg, nonzero = 0, repeats = 0;
    qmpc_p_real total = QMPC_P_G_ZERO;
    qmpc_error_t rc = check_polyline_head(path);
    if (rc != QMPC_OK) {
        return rc;
    }
    for (i = 0; i < path->count; ++i) {
        qmpc_error_t rc = check_point(path->points[i]);
        if (rc != QMPC_OK) {
            return rc;
        }
    }
    nseg = poly_nseg(path);
    for (i = 0; i < nseg; ++i) {
        const qmpc_p_real *a = path->points[i];
        const qmpc_p_real *b = poly_seg_end(path, i);
        qmpc_p_real d[3];
        if (arc != NULL) {
            arc[i] = total;
        }
        if (seg_is_zero(a, b)) {
            if (arc != NULL && ++repeats > QMPC_P_POLY_MAX_REPEATS) {
                return QMPC_ERR_PATH_REPEATS;
            }
            continue;
        }
        repeats = 0;
        d[0] = b[0] - a[0];
        d[1] = b[1] - a[1];
        d[2] = b[2] - a[2];
        total += v_norm_scaled(d);
        ++nonzero;
    }
    if (arc != NULL) {
        arc[nseg] = total;
    }
    if (nonzero == 0) {
        return QMPC_ERR_PATH_TOO_FEW_POINTS;
    }
    if (total < QMPC_P_G_MIN || !(total <= QMPC_P_G_MAX_LENGTH)) {
        return QMPC_ERR_PATH_RANGE;
    }
    return QMPC_OK;
}

/* A prepared polyline, O(1): the table's ends. The segments themselves are checked against
 * the table when a step reads them (qmpc_p_poly_seg). */
static qmpc_error_t check_polyline(const qmpc_p_path_t *path)
{
    qmpc_p_real total;
    qmpc_error_t rc;
    if (path->arc == NULL) {
        return check_polyline_points(path, NULL);
    }
    if ((rc = check_polyline_head(path)) != QMPC_OK) {
        return rc;
    }
    total = path->arc[poly_nseg(path)];
    if (!(path->arc[0] >= QMPC_P_G_ZERO && path->arc[0] <= QMPC_P_G_ZERO) ||
        !(total >= QMPC_P_G_MIN && total <= QMPC_P_G_MAX_LENGTH)) {
        return QMPC_ERR_PATH_ARC;
    }
    return QMPC_OK;
}

/* A polyline's corner tolerance: finite, in [0, the coordinate range] (NaN fails both).
 * The check and prepare both apply it first, so they refuse the same paths with the same code. */
static qmpc_error_t check_corner_tolerance(const qmpc_p_path_t *path)
{
    return path->corner_tolerance >= QMPC_P_G_ZERO && path->corner_tolerance <= QMPC_P_G_MAX
           ? QMPC_OK : QMPC_ERR_PATH_CORNER_TOLERANCE;
}

qmpc_error_t qmpc_p_path_prepare(qmpc_p_path_t *path, qmpc_p_real *arc, int arc_count)
{
    qmpc_error_t rc;
    const qmpc_p_real *old;
    if (path == NULL || arc == NULL) {
        return QMPC_ERR_NULL;
    }
    if (path->kind != QMPC_PATH_POLYLINE) {
        return QMPC_ERR_PATH_KIND;
    }
    if ((rc = check_corner_tolerance(path)) != QMPC_OK) {
        return rc;
    }
    if (path->count < 2) {
        return QMPC_ERR_PATH_TOO_FEW_POINTS;
    }
    if (arc_count < poly_nseg(path) + 1) {
        return QMPC_ERR_PATH_ARC;
    }
    /* check into the caller's table, then keep it only if the path passed: on an error the
     * table's content is unspecified but path->arc is as it was */
    old = path->arc;
    path->arc = NULL;
    rc = check_polyline_points(path, arc);
    path->arc = (rc == QMPC_OK) ? arc : old;
    return rc;
}

static qmpc_error_t check_fields(const qmpc_p_path_t *path)
{
    qmpc_error_t rc;
    switch (path->kind) {
    case QMPC_PATH_LINE:
        if ((rc = check_point(path->origin)) != QMPC_OK) {
            return rc;
        }
        if ((rc = check_direction(path->direction, 0)) != QMPC_OK) {
            return rc;
        }
        return check_size(path->length, 1, QMPC_ERR_PATH_LENGTH);
    case QMPC_PATH_CIRCLE:
        if ((rc = check_point(path->origin)) != QMPC_OK) {
            return rc;
        }
        if ((rc = check_size(path->radius, 0, QMPC_ERR_PATH_RADIUS)) != QMPC_OK) {
            return rc;
        }
        /* the lap is the parameter domain: its spacing bounds the VTP's resolution */
        return (QMPC_P_G_TWO_PI * path->radius > QMPC_P_G_MAX_LENGTH) ? QMPC_ERR_PATH_RANGE
                                                                        : QMPC_OK;
    case QMPC_PATH_SINE:
        if ((rc = check_point(path->origin)) != QMPC_OK) {
            return rc;
        }
        if ((rc = check_direction(path->direction, 1)) != QMPC_OK) {
            return rc;
        }
        if (!QMPC_P_ISFINITE(path->amplitude)) {
            return QMPC_ERR_PATH_NONFINITE;
        }
        if (QMPC_P_FABS(path->amplitude) > QMPC_P_G_MAX) {
            return QMPC_ERR_PATH_RANGE;
        }
        if ((rc = check_size(path->wavelength, 0, QMPC_ERR_PATH_WAVELENGTH)) != QMPC_OK) {
            return rc;
        }
        if ((rc = check_size(path->length, 0, QMPC_ERR_PATH_LENGTH)) != QMPC_OK) {
            return rc;
        }
        if (QMPC_P_FABS(path->amplitude) * QMPC_P_G_TWO_PI >
            QMPC_P_LIT(QMPC_P_SINE_MAX_SLOPE) * path->wavelength) {
            return QMPC_ERR_PATH_SLOPE;
        }
        return QMPC_OK;
    case QMPC_PATH_POLYLINE:
        if ((rc = check_corner_tolerance(path)) != QMPC_OK) {
            return rc;
        }
        return check_polyline(path);
    default:
        return QMPC_ERR_PATH_KIND;
    }
}

/* ---- extent ---------------------------------------------------------------------------- */

/* [lo, hi] (lo <= hi) padded by pad within +-MAX_COORD (false for NaN) */
static int span_within(qmpc_p_real lo, qmpc_p_real hi, qmpc_p_real pad)
{
    const qmpc_p_real room = QMPC_P_G_MAX - pad;
    return -lo <= room && hi <= room;
}

/* The whole path, and every point within pad of it, inside the coordinate range, per axis
 * (a box that holds the path: a line's two ends; a circle's centre +- radius; a sine's
 * centre line from start to end, +- |A| along its lateral; every point of a polyline). A ray
 * has no end: its start only (it leaves every range; the flight ends there). A prepared
 * polyline is O(1) here: a step checks each segment it reads against the same room
 * (qmpc_p_poly_seg). A field-checked path only (check_fields), pad >= 0. */
static qmpc_error_t check_extent(const qmpc_p_path_t *path, qmpc_p_real pad, int prepared_too)
{
    int k, i;
    switch (path->kind) {
    case QMPC_PATH_LINE: {
        const qmpc_p_real n = v_norm_scaled(path->direction);
        for (k = 0; k < 3; ++k) {
            const qmpc_p_real o = path->origin[k];
            const qmpc_p_real e = QMPC_P_ISFINITE(path->length)
                                  ? o + path->length * (path->direction[k] / n) : o;
            if (!span_within(r_min(o, e), r_max(o, e), pad)) {
                return QMPC_ERR_PATH_EXTENT;
            }
        }
        return QMPC_OK;
    }
    case QMPC_PATH_CIRCLE:
        for (k = 0; k < 3; ++k) {
            const qmpc_p_real r = k < 2 ? path->radius : QMPC_P_G_ZERO;
            if (!span_within(path->origin[k] - r, path->origin[k] + r, pad)) {
                return QMPC_ERR_PATH_EXTENT;
            }
        }
        return QMPC_OK;
    case QMPC_PATH_SINE: {
        qmpc_p_real h[3], along[3], lat[3];
        qmpc_p_real n;
        const qmpc_p_real amp = QMPC_P_FABS(path->amplitude);
        h[0] = path->direction[0];
        h[1] = path->direction[1];
        h[2] = QMPC_P_G_ZERO;
        n = v_norm_scaled(h);
        along[0] = h[0] / n;
        along[1] = h[1] / n;
        along[2] = QMPC_P_G_ZERO;
        lat[0] = -along[1];
        lat[1] = along[0];
        lat[2] = QMPC_P_G_ZERO;
        for (k = 0; k < 3; ++k) {
            const qmpc_p_real o = path->origin[k];
            const qmpc_p_real e = o + path->length * along[k];
            const qmpc_p_real w = amp * QMPC_P_FABS(lat[k]);
            if (!span_within(r_min(o, e) - w, r_max(o, e) + w, pad)) {
                return QMPC_ERR_PATH_EXTENT;
            }
        }
        return QMPC_OK;
    }
    default: /* POLYLINE: each point is in range (check_fields); with a pad, within it */
        if (!(pad > QMPC_P_G_ZERO) || (path->arc != NULL && !prepared_too)) {
            return QMPC_OK;
        }
        for (i = 0; i < path->count; ++i) {
            if (!v_within(path->points[i], QMPC_P_G_MAX - pad)) {
                return QMPC_ERR_PATH_EXTENT;
            }
        }
        return QMPC_OK;
    }
}

static int lookahead_valid(qmpc_p_real L)
{
    return QMPC_P_ISFINITE(L) && L >= QMPC_P_G_MIN && L <= QMPC_P_G_MAX;
}

qmpc_error_t qmpc_p_path_check(const qmpc_p_path_t *path)
{
    qmpc_error_t rc;
    if (path == NULL) {
        return QMPC_ERR_NULL;
    }
    if ((rc = check_fields(path)) != QMPC_OK) {
        return rc;
    }
    return check_extent(path, QMPC_P_G_ZERO, 0);
}

qmpc_error_t qmpc_p_path_check_lookahead(const qmpc_p_path_t *path, qmpc_p_real L)
{
    qmpc_error_t rc;
    if ((rc = qmpc_p_path_check(path)) != QMPC_OK) {
        return rc;
    }
    if (!lookahead_valid(L)) {
        return QMPC_ERR_LOOKAHEAD;
    }
    return check_extent(path, L, 1);
}

qmpc_error_t qmpc_p_path_reach(const qmpc_p_path_t *path, qmpc_p_real L)
{
    return check_extent(path, L, 0);
}

/* ---- view ----------------------------------------------------------------------------- */

void qmpc_p_make_view(const qmpc_p_path_t *p, qmpc_p_gview_t *v)
{
    int i;
    v->path = p;
    v->kind = p->kind;
    v->closed = 0;
    v->infinite = 0;
    v->total = QMPC_P_G_ZERO;
    v_copy(p->origin, v->o);
    for (i = 0; i < 3; ++i) {
        v->d[i] = QMPC_P_G_ZERO;
        v->lat[i] = QMPC_P_G_ZERO;
    }
    v->r = QMPC_P_G_ZERO;
    v->cw = 0;
    v->amp = QMPC_P_G_ZERO;
    v->lambda = QMPC_P_G_ONE;
    v->k = QMPC_P_G_ZERO;
    v->slope = QMPC_P_G_ZERO;
    v->nseg = 0;
    v->arc = NULL;
    v->cap = INT_MAX;
    v->fault_code = 0;
    v->fault = &v->fault_code;
    v->room = QMPC_P_G_MAX;
    switch (p->kind) {
    case QMPC_PATH_LINE: {
        qmpc_p_real n = v_norm_scaled(p->direction);
        for (i = 0; i < 3; ++i) {
            v->d[i] = p->direction[i] / n;
        }
        v->infinite = !QMPC_P_ISFINITE(p->length);
        v->total = v->infinite ? QMPC_P_G_ZERO : p->length;
        break;
    }
    case QMPC_PATH_CIRCLE:
        v->r = p->radius;
        v->cw = p->clockwise != 0;
        v->closed = 1;
        v->total = QMPC_P_G_TWO_PI * p->radius;
        break;
    case QMPC_PATH_SINE: {
        qmpc_p_real h[3];
        qmpc_p_real n;
        h[0] = p->direction[0];
        h[1] = p->direction[1];
        h[2] = QMPC_P_G_ZERO;
        n = v_norm_scaled(h);
        v->d[0] = h[0] / n;
        v->d[1] = h[1] / n;
        v->lat[0] = -v->d[1];
        v->lat[1] = v->d[0];
        v->amp = p->amplitude;
        v->lambda = p->wavelength;
        v->k = QMPC_P_G_TWO_PI / p->wavelength;
        v->slope = QMPC_P_FABS(p->amplitude) * v->k;
        v->total = p->length;
        qmpc_p_sine_arc_prepare(v);
        break;
    }
    default: { /* POLYLINE */
        const qmpc_p_real *a;
        const qmpc_p_real *b;
        v->closed = p->closed != 0;
        v->nseg = poly_nseg(p);
        if (p->arc != NULL) {
            v->total = p->arc[v->nseg];
            v->cap = QMPC_P_POLY_WINDOW_SEGMENTS;
            v->arc = p->arc;
            break;
        }
        for (i = 0; i < v->nseg; ++i) {
            v->total += qmpc_p_poly_seg(v, i, &a, &b);
        }
        break;
    }
    }
}

/* ---- dispatch ------------------------------------------------------------------------- */

void qmpc_p_path_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real out[3], int *seg)
{
    *seg = -1;
    switch (v->kind) {
    case QMPC_PATH_LINE: qmpc_p_line_point(v, u, out); break;
    case QMPC_PATH_CIRCLE: qmpc_p_circle_point(v, u, out); break;
    case QMPC_PATH_SINE: qmpc_p_sine_point(v, u, out); break;
    default: qmpc_p_poly_point(v, u, out, seg); break;
    }
}

void qmpc_p_path_end_point(const qmpc_p_gview_t *v, qmpc_p_real out[3])
{
    int seg;
    qmpc_p_path_point(v, v->total, out, &seg);
}

/* nearest point with parameter in [a, b] */
qmpc_p_real qmpc_p_path_nearest(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real a,
                                qmpc_p_real b)
{
    switch (v->kind) {
    case QMPC_PATH_LINE: return r_clamp(qmpc_p_line_along(v, p), a, b);
    case QMPC_PATH_CIRCLE: return qmpc_p_circle_nearest(v, p, a, b);
    case QMPC_PATH_SINE: {
        qmpc_p_real q[3];
        qmpc_p_sine_frame(v, p, q);
        return qmpc_p_sine_nearest(v, q, a, b);
    }
    default: return qmpc_p_poly_nearest(v, p, a, b);
    }
}

int qmpc_p_path_exit(const qmpc_p_gview_t *v, const qmpc_p_real p[3], qmpc_p_real L,
                     qmpc_p_real u0, qmpc_p_real *u_exit)
{
    switch (v->kind) {
    case QMPC_PATH_LINE: return qmpc_p_line_exit(v, p, L, u0, u_exit);
    case QMPC_PATH_CIRCLE: return qmpc_p_circle_exit(v, p, L, u0, u_exit);
    case QMPC_PATH_SINE: {
        qmpc_p_real q[3];
        qmpc_p_sine_frame(v, p, q);
        return qmpc_p_sine_exit(v, q, L, u0, u_exit);
    }
    default: return qmpc_p_poly_exit(v, p, L, u0, u_exit);
    }
}

qmpc_p_real qmpc_p_path_arc(const qmpc_p_gview_t *v, qmpc_p_real u)
{
    return (v->kind == QMPC_PATH_SINE) ? qmpc_p_sine_arc(v, u) : u;
}
