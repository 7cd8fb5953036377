/* quadmpc: NLGL guidance (rules: docs/guidance.md).
 *
 * update(): nearest point in the window [s, s + W] (W = 3 L + distance moved since the
 * previous call, at most one lap on closed paths), held where it would jump unless the previous
 * position confirms the jump, then the first outward crossing of the sphere |x - pos| = L
 * after it. The new state and the output are built in locals and copied
 * out only on success, so a failing call leaves *g and *out untouched.
 */
#include "qmpc_p_geometry.h"
#include "qmpc_p_guidance.h"

/* open finite path: a projection within 64 ulps of the end counts as the end */
static qmpc_p_real snap_end(const qmpc_p_gview_t *v, qmpc_p_real u)
{
    if (!v->closed && !v->infinite &&
        v->total - u <= QMPC_P_LIT(64.0) * QMPC_P_G_EPS * r_max(QMPC_P_G_ONE, v->total)) {
        return v->total;
    }
    return u;
}

/* Off-path recovery (rule 4): the path point `ahead` past the nearest point u, clipped at the
 * end of an open path; on a closed path at most half a lap ahead. Beyond L the vehicle heads
 * for it: back toward the path and forward along it (the approach angle atan(d / (d - L)) to
 * the path tends to 45 degrees far away and to 90 degrees at d = L, where the INTERSECT VTP
 * is the nearest point itself: the VTP is continuous across the boundary). */
static void recovery_point(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real ahead,
                           qmpc_p_real out[3])
{
    qmpc_p_real t;
    int seg;
    if (!(ahead > QMPC_P_G_ZERO)) {
        ahead = QMPC_P_G_ZERO;
    }
    if (v->closed) {
        t = u + r_min(ahead, QMPC_P_G_HALF * v->total);
        if (t >= v->total) {
            t -= v->total;
        }
        t = r_clamp(t, QMPC_P_G_ZERO, v->total);
    } else if (v->infinite) {
        t = u + r_min(ahead, QMPC_P_G_MAX);
    } else {
        t = r_min(u + ahead, v->total);
    }
    qmpc_p_path_point(v, t, out, &seg);
}

/* ---- polyline corners (docs/guidance.md, "Speed planning") ---------------------------- */

/* What a scan of the corners near the progress found. */
typedef struct {
    qmpc_p_real lookahead;     /* largest sphere radius <= L every corner near u allows */
    qmpc_p_real speed;         /* the braking profile's speed at u (plan given), else 0 */
} corner_scan_t;

/* Speed allowed at distance x ahead of a point flown at most at v_at: braking at a_brake
 * after the jerk ramp (cruise a_brake / j_max of distance). */
static qmpc_p_real brake_to(const qmpc_p_speed_plan_t *sp, qmpc_p_real v_at, qmpc_p_real x)
{
    const qmpc_p_real ramp = sp->cruise * sp->a_brake / sp->j_max;
    const qmpc_p_real room = r_max(x - ramp, QMPC_P_G_ZERO);
    return QMPC_P_SQRT(v_at * v_at + QMPC_P_LIT(2.0) * sp->a_brake * room);
}

/* One corner between unit directions e1, e2 (segment lengths l1, l2) at distance x along
 * the path from u (negative: behind). With sin(theta/2) = sqrt((1 - c)/2), c = e1.e2:
 *   the cut of a sphere of radius l past the corner (the chord of its two crossings) is
 *   l sin(theta/2) (long legs) and l^2 / 2r on a sampled curve of radius
 *   r = min(l1, l2) / (2 tan(theta/2)), so the sphere allowed is
 *   ell = min(tol / sin(theta/2), sqrt(2 tol r)), clamped to [corner_floor(), L];
 *   approaching, the sphere is max(ell, |x| - ell/2): it never reaches past the corner
 *   before the vehicle is within 1.5 ell of it, and it grows back after;
 *   the speed at the corner: ell / lead (what that sphere pulls) and v^2 / r_turn <= a_lat,
 *   r_turn = max(min(l1/2, l2/2, ell) / tan(theta/2), tol): the arc the sphere flies. */
/* The smallest corner sphere at a vertex of magnitude mag (the largest of its coordinates'
 * and its arc position): 64 representable spacings there, so the VTP lies ell ahead to within
 * ell / 64 (the rule the guidance's minimum size keeps for the largest path, docs/guidance.md
 * "Accepted sizes"), never below 1 mm and never above that minimum size. A float32 corner
 * near the origin can then honour a tolerance the 0.25 m minimum would cut. */
static qmpc_p_real corner_floor(qmpc_p_real mag)
{
    return r_min(QMPC_P_G_MIN, r_max(QMPC_P_LIT(1.0e-3), QMPC_P_LIT(64.0) * QMPC_P_G_EPS * mag));
}

static void corner(const qmpc_p_real e1[3], const qmpc_p_real e2[3], qmpc_p_real l1,
                   qmpc_p_real l2, qmpc_p_real x, qmpc_p_real L, qmpc_p_real tol,
                   qmpc_p_real floor_, const qmpc_p_speed_plan_t *sp, corner_scan_t *out)
{
    const qmpc_p_real c = r_clamp(v_dot(e1, e2), -QMPC_P_G_ONE, QMPC_P_G_ONE);
    const qmpc_p_real half_sin = QMPC_P_SQRT(QMPC_P_G_HALF * (QMPC_P_G_ONE - c));
    qmpc_p_real cot, t, ell, reach;
    if (!(half_sin > QMPC_P_LIT(1e-6))) {
        return;                                   /* straight on: no corner */
    }
    cot = QMPC_P_SQRT((QMPC_P_G_ONE + c) / (QMPC_P_G_ONE - c));   /* 1 / tan(theta/2) */
    t = QMPC_P_G_HALF * r_min(l1, l2);
    ell = L;                                      /* tolerance 0: plain NLGL corners */
    if (tol > QMPC_P_G_ZERO) {
        ell = r_min(tol / half_sin, QMPC_P_SQRT(QMPC_P_LIT(2.0) * tol * t * cot));
        ell = r_clamp(ell, floor_, L);
        reach = r_max(ell, r_min(L, QMPC_P_FABS(x) - QMPC_P_G_HALF * ell));
        out->lookahead = r_min(out->lookahead, reach);
    }
    if (sp != NULL) {
        const qmpc_p_real r_turn = r_max(cot * r_min(t, ell), r_max(tol, floor_));
        const qmpc_p_real v_c = r_min(ell / sp->lead, QMPC_P_SQRT(sp->a_lat * r_turn));
        if (x >= QMPC_P_G_ZERO) {
            out->speed = r_min(out->speed, brake_to(sp, v_c, x));
        } else if (-x <= ell) {
            out->speed = r_min(out->speed, v_c);  /* still turning */
        }
    }
}

/* The corners within [u - 1.5 L, u + ahead] of a polyline. Bounded: the segments before the
 * scan's start (an unprepared path walks from segment 0: count), then at most
 * QMPC_P_CORNER_SCAN_SEGMENTS segments. */
static void poly_corners(const qmpc_p_gview_t *v, qmpc_p_real u, qmpc_p_real L,
                         qmpc_p_real ahead, const qmpc_p_speed_plan_t *sp, corner_scan_t *out)
{
    const qmpc_p_real tol = v->path->corner_tolerance;
    qmpc_p_real back = QMPC_P_LIT(1.5) * L, a0, cum, rel, prev_len = QMPC_P_G_ZERO;
    qmpc_p_real prev_dir[3] = {QMPC_P_G_ZERO, QMPC_P_G_ZERO, QMPC_P_G_ZERO};
    int i, n, have_prev = 0, wrapped = 0, limit;
    a0 = u - back;
    if (a0 < QMPC_P_G_ZERO) {
        if (v->closed) {
            a0 += v->total;
        } else {
            back = u;
            a0 = QMPC_P_G_ZERO;
        }
    }
    i = qmpc_p_poly_start(v, a0, &cum);
    for (; i < v->nseg; ++i) {                    /* unprepared: to the scan's start */
        const qmpc_p_real *a;
        const qmpc_p_real *b;
        const qmpc_p_real len = qmpc_p_poly_seg(v, i, &a, &b);
        if (cum + len >= a0) {
            break;
        }
        cum += len;
    }
    if (i >= v->nseg) {
        return;
    }
    rel = cum - a0;                               /* arc of segment i's start from a0 */
    limit = QMPC_P_CORNER_SCAN_SEGMENTS;
    for (n = 0; n < limit; ++n) {
        const qmpc_p_real *a;
        const qmpc_p_real *b;
        qmpc_p_real len, dir[3];
        if (i >= v->nseg) {
            if (!v->closed || wrapped) {
                return;                           /* the path's end: nothing beyond */
            }
            i = 0;
            wrapped = 1;
        }
        len = qmpc_p_poly_seg(v, i, &a, &b);
        ++i;
        if (!(len > QMPC_P_G_ZERO)) {
            continue;
        }
        if (rel - back > ahead) {
            return;
        }
        dir[0] = (b[0] - a[0]) / len;
        dir[1] = (b[1] - a[1]) / len;
        dir[2] = (b[2] - a[2]) / len;
        if (have_prev) {
            const qmpc_p_real mag = r_max(r_max(QMPC_P_FABS(a[0]), QMPC_P_FABS(a[1])),
                                          r_max(QMPC_P_FABS(a[2]), v->total));
            corner(prev_dir, dir, prev_len, len, rel - back, L, tol, corner_floor(mag), sp, out);
        }
        v_copy(dir, prev_dir);
        prev_len = len;
        have_prev = 1;
        rel += len;
    }
    if (sp != NULL) {        /* cut short: brake as if the tightest corner waited there */
        out->speed = r_min(out->speed, brake_to(sp, QMPC_P_SQRT(sp->a_lat * r_max(tol,
                                                                       QMPC_P_G_MIN)),
                                                rel - back));
    }
}

static qmpc_error_t check_position(const qmpc_p_real pos[3])
{
    if (!v_finite(pos) || !v_in_range(pos)) {
        return QMPC_ERR_POSITION;
    }
    return QMPC_OK;
}

static int state_ok(const qmpc_p_guidance_t *g, const qmpc_p_gview_t *v)
{
    if (g->magic != QMPC_P_GUIDANCE_MAGIC || g->kind != v->kind) {
        return 0;
    }
    if (!QMPC_P_ISFINITE(g->s) || g->s < QMPC_P_G_ZERO || !QMPC_P_ISFINITE(g->progress) ||
        g->progress < QMPC_P_G_ZERO || !v_finite(g->last_pos) || g->lap < 0 ||
        (g->done != 0 && g->done != 1)) {
        return 0;
    }
    if (v->closed) {
        return g->s < v->total && g->done == 0;
    }
    if (g->lap != 0) {
        return 0;
    }
    return v->infinite ? (g->done == 0) : (g->s <= v->total);
}

qmpc_error_t qmpc_p_guidance_init(qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                         const qmpc_p_real pos[3])
{
    qmpc_p_gview_t v;
    qmpc_p_guidance_t ng;
    qmpc_p_real u, x[3];
    qmpc_error_t rc;
    int seg;
    if (g == NULL || path == NULL || pos == NULL) {
        return QMPC_ERR_NULL;
    }
    if ((rc = qmpc_p_path_check(path)) != QMPC_OK) {
        return rc;
    }
    if ((rc = check_position(pos)) != QMPC_OK) {
        return rc;
    }
    qmpc_p_make_view(path, &v);
    v.cap = INT_MAX;        /* the global projection reads (and checks) every segment, once */
    if (v.infinite) {
        u = r_max(qmpc_p_line_along(&v, pos), QMPC_P_G_ZERO);
    } else {
        u = snap_end(&v, qmpc_p_path_nearest(&v, pos, QMPC_P_G_ZERO, v.total));
    }
    if (v.closed && u >= v.total) {
        u = QMPC_P_G_ZERO;
    }
    qmpc_p_path_point(&v, u, x, &seg);
    ng.s = u;
    ng.lap = 0;
    ng.progress = qmpc_p_path_arc(&v, u);
    v_copy(pos, ng.last_pos);
    ng.kind = v.kind;
    ng.segment = seg;
    ng.done = (!v.closed && !v.infinite && u >= v.total) ? 1 : 0;
    ng.magic = QMPC_P_GUIDANCE_MAGIC;
    if (v.fault_code != 0) {
        return (qmpc_error_t)v.fault_code;
    }
    if (!QMPC_P_ISFINITE(ng.s) || !QMPC_P_ISFINITE(ng.progress) || !v_finite(x)) {
        return QMPC_ERR_NUMERIC;
    }
    *g = ng;
    return QMPC_OK;
}

qmpc_error_t qmpc_p_guidance_update(qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                           const qmpc_p_real pos[3], qmpc_p_real L, qmpc_p_vtp_t *out)
{
    qmpc_p_gview_t v;
    qmpc_p_guidance_t ng;
    qmpc_p_vtp_t res;
    qmpc_p_real moved, win, a, b, u, ue, progress, advance;
    qmpc_error_t rc;
    int seg, vseg;
    if (g == NULL || path == NULL || pos == NULL || out == NULL) {
        return QMPC_ERR_NULL;
    }
    if ((rc = qmpc_p_path_check(path)) != QMPC_OK) {
        return rc;
    }
    if ((rc = check_position(pos)) != QMPC_OK) {
        return rc;
    }
    if (!QMPC_P_ISFINITE(L) || !(L >= QMPC_P_G_MIN) || L > QMPC_P_G_MAX) {
        return QMPC_ERR_LOOKAHEAD;
    }
    if ((rc = qmpc_p_path_reach(path, L)) != QMPC_OK) {      /* the path within L of range */
        return rc;
    }
    qmpc_p_make_view(path, &v);
    v.room = QMPC_P_G_MAX - L;
    if (!state_ok(g, &v)) {
        return QMPC_ERR_GUIDANCE_STATE;
    }
    ng = *g;

    /* 1. bounded forward projection */
    moved = QMPC_P_SQRT(v_dist2(pos, g->last_pos));
    win = QMPC_P_LIT(QMPC_P_GUIDANCE_WINDOW_FACTOR) * L + moved;
    a = g->s;
    if (v.closed) {
        b = a + r_min(win, v.total);
    } else if (v.infinite) {
        b = a + win;
    } else {
        b = r_min(a + win, v.total);
    }
    u = snap_end(&v, r_clamp(qmpc_p_path_nearest(&v, pos, a, b), a, b));

    /* 1b. jump guard: an advance the vehicle's own motion cannot explain, or a large one after
     * a sudden displacement, stands only if the previous position agrees (docs/guidance.md) */
    res.jump = QMPC_P_GUIDANCE_JUMP_NONE;
    advance = qmpc_p_path_arc(&v, u) - qmpc_p_path_arc(&v, a);
    if (advance > L + moved || (moved > L && advance > L)) {
        qmpc_p_real held[3], cand[3];
        int hs, cs;
        qmpc_p_path_point(&v, a, held, &hs);
        qmpc_p_path_point(&v, u, cand, &cs);
        if (v_dist2(g->last_pos, cand) < v_dist2(g->last_pos, held)) {
            res.jump = QMPC_P_GUIDANCE_JUMP_ACCEPTED;
        } else {
            res.jump = QMPC_P_GUIDANCE_JUMP_REFUSED;
            u = a;
        }
    }
    if (v.closed && u >= v.total) {
        if (ng.lap == INT32_MAX) {
            return QMPC_ERR_NUMERIC;
        }
        u -= v.total;
        if (!(u >= QMPC_P_G_ZERO) || u >= v.total) {
            u = QMPC_P_G_ZERO;
        }
        ng.lap += 1;
    }
    ng.s = u;
    qmpc_p_path_point(&v, u, res.nearest, &seg);
    res.cross_track = QMPC_P_SQRT(v_dist2(pos, res.nearest));
    if (!v.closed && !v.infinite && u >= v.total) {
        ng.done = 1;
    }

    /* 2. virtual target point; near a polyline corner the sphere shrinks so that its cut
     * stays within the corner tolerance, and never below what reaches the nearest point */
    res.lookahead = L;
    if (v.kind == QMPC_PATH_POLYLINE && path->corner_tolerance > QMPC_P_G_ZERO && !ng.done
        && res.cross_track <= L) {
        corner_scan_t cs;
        cs.lookahead = L;
        cs.speed = QMPC_P_G_ZERO;
        poly_corners(&v, u, L, QMPC_P_LIT(1.5) * L, NULL, &cs);
        res.lookahead = r_min(L, r_max(cs.lookahead, res.cross_track + QMPC_P_G_HALF
                                                                       * cs.lookahead));
    }
    if (ng.done) {
        res.mode = QMPC_GUIDANCE_END;
        qmpc_p_path_end_point(&v, res.vtp);
    } else if (res.cross_track > L) {
        res.mode = QMPC_GUIDANCE_RECOVERING;
        recovery_point(&v, u, res.cross_track - L, res.vtp);
    } else if (qmpc_p_path_exit(&v, pos, res.lookahead, u, &ue)) {
        res.mode = QMPC_GUIDANCE_INTERSECT;
        qmpc_p_path_point(&v, ue, res.vtp, &vseg);
    } else if (v.closed) {
        res.mode = QMPC_GUIDANCE_ENCLOSED;
        ue = (v.kind == QMPC_PATH_CIRCLE) ? qmpc_p_circle_farthest(&v, pos, u)
                                            : qmpc_p_poly_farthest(&v, pos, u);
        qmpc_p_path_point(&v, ue, res.vtp, &vseg);
    } else {
        res.mode = QMPC_GUIDANCE_END;
        qmpc_p_path_end_point(&v, res.vtp);
    }

    /* 3. progress (monotonic by construction; the max guards rounding) */
    progress = qmpc_p_path_arc(&v, u);
    if (v.closed) {
        progress += (qmpc_p_real)ng.lap * v.total;
    }
    progress = r_max(progress, g->progress);
    res.progress = progress;
    ng.progress = progress;
    ng.segment = seg;
    v_copy(pos, ng.last_pos);

    if (v.fault_code != 0) {     /* a prepared polyline's segment disagreed with its table */
        return (qmpc_error_t)v.fault_code;
    }
    if (!v_finite(res.vtp) || !v_finite(res.nearest) || !QMPC_P_ISFINITE(res.cross_track) ||
        !QMPC_P_ISFINITE(res.progress) || !QMPC_P_ISFINITE(ng.s) ||
        !QMPC_P_ISFINITE(res.lookahead)) {
        return QMPC_ERR_NUMERIC;
    }
    *g = ng;
    *out = res;
    return QMPC_OK;
}

static int positive_finite(qmpc_p_real x)
{
    return QMPC_P_ISFINITE(x) && x > QMPC_P_G_ZERO;
}

qmpc_error_t qmpc_p_guidance_speed(const qmpc_p_guidance_t *g, const qmpc_p_path_t *path,
                                   qmpc_p_real L, const qmpc_p_speed_plan_t *plan,
                                   qmpc_p_real *speed)
{
    qmpc_p_gview_t v;
    corner_scan_t cs;
    qmpc_error_t rc;
    if (g == NULL || path == NULL || plan == NULL || speed == NULL) {
        return QMPC_ERR_NULL;
    }
    if ((rc = qmpc_p_path_check(path)) != QMPC_OK) {
        return rc;
    }
    if (!QMPC_P_ISFINITE(L) || !(L >= QMPC_P_G_MIN) || L > QMPC_P_G_MAX) {
        return QMPC_ERR_LOOKAHEAD;
    }
    if ((rc = qmpc_p_path_reach(path, L)) != QMPC_OK) {
        return rc;
    }
    if (!(positive_finite(plan->cruise) && positive_finite(plan->lead)
          && positive_finite(plan->a_lat) && positive_finite(plan->a_brake)
          && positive_finite(plan->j_max))) {
        return QMPC_ERR_SPEED_PLAN;
    }
    qmpc_p_make_view(path, &v);
    v.room = QMPC_P_G_MAX - L;
    if (!state_ok(g, &v)) {
        return QMPC_ERR_GUIDANCE_STATE;
    }
    cs.lookahead = L;
    cs.speed = plan->cruise;
    switch (v.kind) {
    case QMPC_PATH_CIRCLE:               /* flown at radius r (less the NLGL offset L^2 / 2r) */
        cs.speed = r_min(cs.speed, QMPC_P_SQRT(plan->a_lat * v.r));
        break;
    case QMPC_PATH_SINE:                 /* the peaks' curvature |A| k^2, everywhere */
        if (v.amp != QMPC_P_G_ZERO) {
            cs.speed = r_min(cs.speed, QMPC_P_SQRT(plan->a_lat / (v.slope * v.k)));
        }
        break;
    case QMPC_PATH_POLYLINE:
        if (!g->done) {
            /* far enough ahead to brake from cruise to a stop, and the sphere's reach */
            const qmpc_p_real ahead = QMPC_P_LIT(1.5) * L + plan->cruise * plan->a_brake
                                      / plan->j_max + plan->cruise * plan->cruise
                                      / (QMPC_P_LIT(2.0) * plan->a_brake);
            poly_corners(&v, g->s, L, r_min(ahead, QMPC_P_G_MAX_LENGTH), plan, &cs);
        }
        break;
    default:
        break;
    }
    /* the carrot pulls at most lookahead / lead (docs/flight.md, "Target shaping") */
    cs.speed = r_min(cs.speed, cs.lookahead / plan->lead);
    if (v.fault_code != 0) {
        /* a prepared segment ahead of the update's window disagrees with its table: crawl
         * (the update refuses it when its window reaches it) */
        cs.speed = r_min(cs.speed, QMPC_P_SQRT(plan->a_lat * QMPC_P_G_MIN));
    }
    if (!(QMPC_P_ISFINITE(cs.speed) && cs.speed > QMPC_P_G_ZERO)) {
        return QMPC_ERR_NUMERIC;
    }
    *speed = cs.speed;
    return QMPC_OK;
}
