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
    qmpc_p_make_view(path, &v);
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

    /* 2. virtual target point */
    if (ng.done) {
        res.mode = QMPC_GUIDANCE_END;
        qmpc_p_path_end_point(&v, res.vtp);
    } else if (res.cross_track > L) {
        res.mode = QMPC_GUIDANCE_RECOVERING;
        recovery_point(&v, u, res.cross_track - L, res.vtp);
    } else if (qmpc_p_path_exit(&v, pos, L, u, &ue)) {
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
        !QMPC_P_ISFINITE(res.progress) || !QMPC_P_ISFINITE(ng.s)) {
        return QMPC_ERR_NUMERIC;
    }
    *g = ng;
    *out = res;
    return QMPC_OK;
}
