/* quadmpc: the thin-QR factorization of the active set of the axis solver (qmpc_x_axis.c).
 * A part of that one translation unit, included once by it after its types and
 * macros, so that the hot loops stay inline: static functions, not a header to
 * include anywhere else. */
#ifndef QMPC_X_AXIS_QR_H
#define QMPC_X_AXIS_QR_H
#ifndef QMPC_X_AXIS_C
#error "qmpc_x_axis_qr.h is a part of qmpc_x_axis.c"
#endif

/* ------------------------------------------------------------------------ factorization */

static qmpc_p_real hypot2(qmpc_p_real a, qmpc_p_real b)
{
    const qmpc_p_real fa = QMPC_P_FABS(a), fb = QMPC_P_FABS(b);
    const qmpc_p_real big = fa > fb ? fa : fb;
    const qmpc_p_real small = fa > fb ? fb : fa;
    qmpc_p_real t;
    if (big == ZERO) {
        return ZERO;
    }
    t = small / big;
    return big * QMPC_P_SQRT(ONE + t * t);
}

/* One classical Gram-Schmidt pass against the q active columns: c = Q^T z, z -= Q c,
 * d1 (+)= c. The q dot products are independent of each other. */
INLINE void gs_pass(const gi_t *s, int nv, qmpc_p_real d1[NV], qmpc_p_real z[NV], int first)
{
    const int q = s->q;
    qmpc_p_real c[NV];
    int i, j;
    for (j = 0; j < q; ++j) {
        const qmpc_p_real *qj = s->Q[j];
        qmpc_p_real acc = qj[0] * z[0];
        QMPC_X_UNROLL
        for (i = 1; i < nv; ++i) {
            acc += qj[i] * z[i];
        }
        c[j] = acc;
        d1[j] = first ? acc : d1[j] + acc;
    }
    for (j = 0; j < q; ++j) {
        const qmpc_p_real *qj = s->Q[j];
        const qmpc_p_real cj = c[j];
        QMPC_X_UNROLL
        for (i = 0; i < nv; ++i) {
            z[i] -= cj * qj[i];
        }
    }
}

/* For the normal n (|n|^2 = nn): d1 = Q^T n and z = n - Q d1, the part of n outside the
 * active span, which is the primal step direction; returns |z|^2. Classical Gram-Schmidt,
 * repeated once when the first pass cancels too much of |n|^2 (|z|^2 * QMPC_X_REORTH <= nn;
 * "twice is enough"). */
INLINE qmpc_p_real direction(const gi_t *s, int nv, const qmpc_p_real n[NV], qmpc_p_real nn,
                             qmpc_p_real d1[NV], qmpc_p_real z[NV])
{
    qmpc_p_real zz;
    int i;
    QMPC_X_UNROLL
    for (i = 0; i < nv; ++i) {
        z[i] = n[i];
    }
    if (s->q == 0) {
        return nn;
    }
    gs_pass(s, nv, d1, z, 1);
    zz = z[0] * z[0];
    QMPC_X_UNROLL
    for (i = 1; i < nv; ++i) {
        zz += z[i] * z[i];
    }
    if (!(zz * QMPC_X_REORTH > nn)) {
        gs_pass(s, nv, d1, z, 0);
        zz = z[0] * z[0];
        QMPC_X_UNROLL
        for (i = 1; i < nv; ++i) {
            zz += z[i] * z[i];
        }
    }
    return zz;
}

/* r = R^-1 d1 (back substitution over the q active columns). */
INLINE void back_solve(const gi_t *s, const qmpc_p_real d1[NV], qmpc_p_real r[NV])
{
    int k, i;
    for (k = s->q - 1; k >= 0; --k) {
        qmpc_p_real acc = d1[k];
        for (i = k + 1; i < s->q; ++i) {
            acc -= s->R[i][k] * r[i];
        }
        r[k] = acc / s->R[k][k];
    }
}

/* Append the constraint whose d1 and residual z (|z|^2 = zz > 0) are given. */
INLINE void append(gi_t *s, int nv, int id, const qmpc_p_real d1[NV], const qmpc_p_real z[NV],
                   qmpc_p_real zz)
{
    const int q = s->q;
    const qmpc_p_real zn = QMPC_P_SQRT(zz);
    const qmpc_p_real inv = ONE / zn;
    int i;
    QMPC_X_UNROLL
    for (i = 0; i < nv; ++i) {
        s->Q[q][i] = z[i] * inv;
    }
    for (i = 0; i < q; ++i) {
        s->R[q][i] = d1[i];
    }
    s->R[q][q] = zn;
    s->act[q] = (short)id;
    s->pen[id >> 1] = -QMPC_P_INF;
    s->q = q + 1;
}

/* Remove the active constraint at position k; Givens rotations restore R to triangular
 * form (rows k.. of R, columns k.. of Q). The multiplier of the one being added moves down. */
INLINE void drop(gi_t *s, int nv, int k)
{
    const int q = s->q;
    int col, i, cc;
    s->pen[s->act[k] >> 1] = ZERO;
    for (col = k; col < q - 1; ++col) {
        s->act[col] = s->act[col + 1];
        s->u[col] = s->u[col + 1];
        for (i = 0; i <= col + 1; ++i) {
            s->R[col][i] = s->R[col + 1][i];
        }
    }
    s->u[q - 1] = s->u[q];
    for (col = k; col < q - 1; ++col) {
        const qmpc_p_real a = s->R[col][col], b = s->R[col][col + 1];
        const qmpc_p_real h = hypot2(a, b);
        if (h != ZERO) {
            const qmpc_p_real c = a / h, sn = b / h;
            qmpc_p_real *qa = s->Q[col], *qb = s->Q[col + 1];
            s->R[col][col] = h;
            s->R[col][col + 1] = ZERO;
            for (cc = col + 1; cc < q - 1; ++cc) {
                const qmpc_p_real ra = s->R[cc][col], rb = s->R[cc][col + 1];
                s->R[cc][col] = c * ra + sn * rb;
                s->R[cc][col + 1] = -sn * ra + c * rb;
            }
            QMPC_X_UNROLL
            for (i = 0; i < nv; ++i) {
                const qmpc_p_real ja = qa[i], jb = qb[i];
                qa[i] = c * ja + sn * jb;
                qb[i] = -sn * ja + c * jb;
            }
        }
    }
    s->q = q - 1;
}

#endif /* QMPC_X_AXIS_QR_H */
