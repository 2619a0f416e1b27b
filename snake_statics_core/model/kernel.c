/* The model of snake_statics_core.model, compiled: the chain (Eqs. 18-20), the joint residuals (Eq. 16) and
 * their Jacobian for a batch of samples (rows), in loops over the joints. The formulas, symbols and equation
 * numbers are those of kinematics.py and equations.py, which document them and call this file: it is their
 * one implementation (no other code calls it).
 *
 * Arrays are C-contiguous float64, taken through the buffer protocol (numpy arrays, no numpy headers).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct { Py_buffer b; int used; } Buf;

static int get(PyObject *o, Buf *x, int writable, const char *name) {
    x->used = 0;
    if (o == Py_None) { x->b.buf = NULL; return 0; }
    if (PyObject_GetBuffer(o, &x->b, PyBUF_C_CONTIGUOUS | (writable ? PyBUF_WRITABLE : 0)) < 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a C-contiguous float64 array", name);
        return -1;
    }
    x->used = 1;
    return 0;
}

/* At least ``count`` doubles in a buffer the caller sized (n, m given separately): a ValueError otherwise, so
 * that a wrong shape from Python is an error, never a read or write past the end. */
static int need(const Buf *x, Py_ssize_t count, const char *name) {
    if (x->b.len < count * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "%s holds %zd doubles, %zd needed", name, x->b.len / (Py_ssize_t)sizeof(double),
                     count);
        return -1;
    }
    return 0;
}

static void release(Buf *x, int n) { for (int i = 0; i < n; i++) if (x[i].used) PyBuffer_Release(&x[i].b); }

#define D(i) ((double *)buf[i].b.buf)

static inline void cross3(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The chain of one sample: link orientations Ri (n_links, 3, 3), centres pi (n_links, 3), rolling axes wi,
 * contact points ci and their rates ei (n_joints, 3), half-angle sines si and cosines cci, the tip ti.
 * The current link's orientation and centre are carried in locals (the outputs are only written): the same
 * operations in the same order as the matrix form in the comments, so the same bits, in about two thirds of the
 * instructions (the compiler cannot keep values in registers across stores through pointers that may alias);
 * not in less time, measured: the chain's latency, not its instruction count, bounds it. */
static void chain_one(Py_ssize_t nj, const double *th, const double *ax, const double *bd, double L, double R,
                      double tip_arm, const double *base, double *Ri, double *pi, double *wi, double *ci,
                      double *ei, double *si, double *cci, double *ti) {
    double r0 = 1.0, r1 = 0.0, r2 = 0.0, r3 = 0.0, r4 = 1.0, r5 = 0.0, r6 = 0.0, r7 = 0.0, r8 = 1.0;   /* Eq. (18) */
    double p0 = base[0], p1 = base[1], p2 = base[2];
    const double span = L - 2.0 * R, half = L / 2.0 - R;
    for (int j = 0; j < 9; j++) Ri[j] = (j % 4 == 0);
    pi[0] = p0; pi[1] = p1; pi[2] = p2;
    for (Py_ssize_t k = 0; k < nj; k++) {
        const double a0 = ax[3 * k], a1 = ax[3 * k + 1], a2 = ax[3 * k + 2];
        const double b0 = bd[3 * k], b1 = bd[3 * k + 1], b2 = bd[3 * k + 2];
        const double sh = sin(0.5 * th[k]), ch = cos(0.5 * th[k]);
        si[k] = sh; cci[k] = ch;
        const double rho = span * ch + 2.0 * R;                          /* Eq. (19) */
        const double n0 = sh * b0, n1 = sh * b1, n2 = sh * b2 + ch;      /* n = s b + c z (b in x-y) */
        const double u0 = rho * n0, u1 = rho * n1, u2 = rho * n2;
        const double v0 = R * n0, v1 = R * n1, v2 = half + R * n2;
        const double e0 = 0.5 * R * ch * b0, e1 = 0.5 * R * ch * b1, e2 = 0.5 * R * (ch * b2 - sh);
        double *e = ei + 3 * k, *w = wi + 3 * k, *c = ci + 3 * k, *pn = pi + 3 * (k + 1);
        e[0] = r0 * e0 + r1 * e1 + r2 * e2; e[1] = r3 * e0 + r4 * e1 + r5 * e2; e[2] = r6 * e0 + r7 * e1 + r8 * e2;
        w[0] = r0 * a0 + r1 * a1 + r2 * a2; w[1] = r3 * a0 + r4 * a1 + r5 * a2; w[2] = r6 * a0 + r7 * a1 + r8 * a2;
        c[0] = p0 + (r0 * v0 + r1 * v1 + r2 * v2);                       /* c_k = p_k + R_k v */
        c[1] = p1 + (r3 * v0 + r4 * v1 + r5 * v2);
        c[2] = p2 + (r6 * v0 + r7 * v1 + r8 * v2);
        p0 = p0 + (r0 * u0 + r1 * u1 + r2 * u2);                         /* p_{k+1} = p_k + R_k u */
        p1 = p1 + (r3 * u0 + r4 * u1 + r5 * u2);
        p2 = p2 + (r6 * u0 + r7 * u1 + r8 * u2);
        pn[0] = p0; pn[1] = p1; pn[2] = p2;
        /* Rot(a, theta) = I + sin(theta) K + (1 - cos(theta)) K^2, K = [a]_x, K^2 = a a^T - I */
        const double st = 2.0 * sh * ch, omc = 2.0 * sh * sh;
        const double q0 = 1.0 + omc * (a0 * a0 - 1.0), q1 = st * -a2 + omc * (a0 * a1), q2 = st * a1 + omc * (a0 * a2);
        const double q3 = st * a2 + omc * (a1 * a0), q4 = 1.0 + omc * (a1 * a1 - 1.0), q5 = st * -a0 + omc * (a1 * a2);
        const double q6 = st * -a1 + omc * (a2 * a0), q7 = st * a0 + omc * (a2 * a1), q8 = 1.0 + omc * (a2 * a2 - 1.0);
        /* R_{k+1} = R_k Rot, Eq. (20) */
        const double m0 = r0 * q0 + r1 * q3 + r2 * q6, m1 = r0 * q1 + r1 * q4 + r2 * q7, m2 = r0 * q2 + r1 * q5 + r2 * q8;
        const double m3 = r3 * q0 + r4 * q3 + r5 * q6, m4 = r3 * q1 + r4 * q4 + r5 * q7, m5 = r3 * q2 + r4 * q5 + r5 * q8;
        const double m6 = r6 * q0 + r7 * q3 + r8 * q6, m7 = r6 * q1 + r7 * q4 + r8 * q7, m8 = r6 * q2 + r7 * q5 + r8 * q8;
        r0 = m0; r1 = m1; r2 = m2; r3 = m3; r4 = m4; r5 = m5; r6 = m6; r7 = m7; r8 = m8;
        double *Rn = Ri + 9 * (k + 1);
        Rn[0] = r0; Rn[1] = r1; Rn[2] = r2; Rn[3] = r3; Rn[4] = r4; Rn[5] = r5; Rn[6] = r6; Rn[7] = r7; Rn[8] = r8;
    }
    ti[0] = p0 + tip_arm * r2; ti[1] = p1 + tip_arm * r5; ti[2] = p2 + tip_arm * r8;   /* the tip */
}

/* The robot and one sample's loads: what the residual of one sample reads. */
typedef struct {
    Py_ssize_t nj;
    const double *ax, *bd, *base, *mass, *dm;      /* axes, bends (nj, 3), base (3), masses (nj + 1), distal mass (nj) */
    double L, R, tip_arm, m_tip, mu;
    const double *hT, *dT, *g, *F, *M;             /* (nj), (nj), (3), (3) or NULL, (3) or NULL */
} Model;

/* The terms of one sample's residual (pointers into arrays of one sample). */
typedef struct {
    double *tau, *s, *c, *w, *Q, *gw, *e, *slope, *fac, *arm, *fw, *rot, *pos, *con, *tip, *first;
} Terms;

/* Joint residuals tau_k = dV/dtheta_k (Eq. (16)) and their terms at th, for one sample. */
static void residual_one(const Model *m, const double *th, Terms *t) {
    const Py_ssize_t nj = m->nj;
    chain_one(nj, th, m->ax, m->bd, m->L, m->R, m->tip_arm, m->base, t->rot, t->pos, t->w, t->con, t->e, t->s,
              t->c, t->tip);
    /* first moment of the distal masses, sum_{i>k} m_i p_i (+ the tip mass), and Q_k = first_k - m_k c_k */
    double acc[3] = {m->m_tip * t->tip[0], m->m_tip * t->tip[1], m->m_tip * t->tip[2]}, macc = m->m_tip;
    for (Py_ssize_t k = nj - 1; k >= 0; k--) {
        double mk = m->mass[k + 1];
        for (int j = 0; j < 3; j++) acc[j] += mk * t->pos[3 * (k + 1) + j];
        macc += mk;
        for (int j = 0; j < 3; j++) {
            t->first[3 * k + j] = acc[j];
            t->Q[3 * k + j] = acc[j] - macc * t->con[3 * k + j];
        }
    }
    double wrap = 0.0;
    for (Py_ssize_t k = 0; k < nj; k++) {
        double sl = t->s[k] * m->hT[k] - t->c[k] * m->dT[k];                 /* Eqs. (1)-(4) */
        t->slope[k] = sl;
        double r = sl;
        if (t->fac) {
            double f = exp(-m->mu * wrap);
            t->fac[k] = f;
            r = sl * f;
            wrap += fabs(th[k]);
        }
        double *gwk = t->gw + 3 * k;
        cross3(m->g, t->w + 3 * k, gwk);                                      /* g x w_k */
        r -= dot3(t->Q + 3 * k, gwk);                                         /* Eq. (16) */
        if (m->F) {
            double *ak = t->arm + 3 * k, *fk = t->fw + 3 * k;
            for (int j = 0; j < 3; j++) ak[j] = t->tip[j] - t->con[3 * k + j];
            cross3(m->F, t->w + 3 * k, fk);                                   /* F x w_k */
            r -= dot3(ak, fk);
        }
        if (m->M) r -= dot3(t->w + 3 * k, m->M);
        t->tau[k] = r;
    }
}

/* d tau / d theta (nj, nj) of one sample from its residual's terms at th. */
static void jacobian_one(const Model *m, const double *th, const Terms *t, double *H) {
    const Py_ssize_t nj = m->nj;
    const double *restrict w = t->w, *restrict g = m->g, *restrict F = m->F;
    double *restrict Hr = H;                            /* (the terms' arrays and H never overlap) */
    const double g0 = g[0], g1 = g[1], g2 = g[2];
    for (Py_ssize_t l = 0; l < nj; l++) {
        const double wl0 = w[3 * l], wl1 = w[3 * l + 1], wl2 = w[3 * l + 2];
        const double Ql0 = t->Q[3 * l], Ql1 = t->Q[3 * l + 1], Ql2 = t->Q[3 * l + 2];
        const double wg = wl0 * g0 + wl1 * g1 + wl2 * g2, Qg = Ql0 * g0 + Ql1 * g1 + Ql2 * g2;
        if (F) {
            const double *al = t->arm + 3 * l;
            const double al0 = al[0], al1 = al[1], al2 = al[2];
            const double wF = dot3(w + 3 * l, F), aF = dot3(al, F);
            for (Py_ssize_t k = 0; k <= l; k++) {      /* H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g), l >= k */
                const double *wk = w + 3 * k;
                const double ww = wk[0] * wl0 + wk[1] * wl1 + wk[2] * wl2;
                double h = -(wk[0] * Ql0 + wk[1] * Ql1 + wk[2] * Ql2) * wg + ww * Qg;
                h += -(wk[0] * al0 + wk[1] * al1 + wk[2] * al2) * wF + ww * aF;   /* the tip force: a unit mass at the tip */
                Hr[k * nj + l] = h;
                Hr[l * nj + k] = h;
            }
        } else {
            for (Py_ssize_t k = 0; k <= l; k++) {
                const double *wk = w + 3 * k;
                const double ww = wk[0] * wl0 + wk[1] * wl1 + wk[2] * wl2;
                const double h = -(wk[0] * Ql0 + wk[1] * Ql1 + wk[2] * Ql2) * wg + ww * Qg;
                Hr[k * nj + l] = h;
                Hr[l * nj + k] = h;
            }
        }
    }
    if (m->M) {                                         /* d w_k/d theta_l = w_l x w_k (l < k): -w_k . (M x w_l) */
        for (Py_ssize_t l = 0; l < nj; l++) {
            double mw[3];
            cross3(m->M, t->w + 3 * l, mw);
            for (Py_ssize_t k = l + 1; k < nj; k++) H[k * nj + l] -= dot3(t->w + 3 * k, mw);
        }
    }
    for (Py_ssize_t k = 0; k < nj; k++) {
        double curv = 0.5 * (t->s[k] * m->dT[k] + t->c[k] * m->hT[k]);      /* sum_j T_j d^2 l_jk / dtheta_k^2 */
        if (t->fac) {
            curv *= t->fac[k];
            double st = t->slope[k] * t->fac[k];
            for (Py_ssize_t l = 0; l < k; l++) {         /* d a_k/d theta_l = -mu sign(theta_l) a_k, l < k */
                double sg = (th[l] > 0.0) - (th[l] < 0.0);
                H[k * nj + l] += st * (-m->mu * sg);
            }
        }
        double d = m->dm[k] * dot3(t->e + 3 * k, t->gw + 3 * k) + curv;
        if (m->F) d += dot3(t->e + 3 * k, t->fw + 3 * k);
        H[k * nj + k] += d;
    }
}

/* The terms of sample i of batch arrays. */
static Terms terms_of(Buf *buf, int first_index, Py_ssize_t i, Py_ssize_t nj) {
    const Py_ssize_t n = nj + 1;
    double **p[16];
    Terms t;
    double *const base[16] = {D(first_index), D(first_index + 1), D(first_index + 2), D(first_index + 3),
                              D(first_index + 4), D(first_index + 5), D(first_index + 6), D(first_index + 7),
                              D(first_index + 8), D(first_index + 9), D(first_index + 10), D(first_index + 11),
                              D(first_index + 12), D(first_index + 13), D(first_index + 14), D(first_index + 15)};
    const Py_ssize_t size[16] = {nj, nj, nj, 3 * nj, 3 * nj, 3 * nj, 3 * nj, nj, nj, 3 * nj, 3 * nj, 9 * n, 3 * n,
                                 3 * nj, 3, 3 * nj};
    p[0] = &t.tau; p[1] = &t.s; p[2] = &t.c; p[3] = &t.w; p[4] = &t.Q; p[5] = &t.gw; p[6] = &t.e; p[7] = &t.slope;
    p[8] = &t.fac; p[9] = &t.arm; p[10] = &t.fw; p[11] = &t.rot; p[12] = &t.pos; p[13] = &t.con; p[14] = &t.tip;
    p[15] = &t.first;
    for (int j = 0; j < 16; j++) *p[j] = base[j] ? base[j] + i * size[j] : NULL;
    return t;
}

/* The model of sample i (per-sample loads of batch arrays; a (3,) or (nj,) array serves every sample). */
static Model model_of(Py_ssize_t nj, const double *ax, const double *bd, const double *sc, const double *base,
                      const double *mass, const double *dm, const double *hT, const double *dT, const double *g,
                      const double *F, const double *M, Py_ssize_t i) {
    Model m = {nj, ax, bd, base, mass, dm, sc[0], sc[1], sc[2], sc[3], sc[4], hT + i * nj, dT + i * nj, g + 3 * i,
               F ? F + 3 * i : NULL, M ? M + 3 * i : NULL};
    return m;
}

/* chain(n_samples, n_joints, theta, axes, bends, scalars[L, R, tip_arm], base,
 *       rot, pos, w, contacts, e, s, c, tip) */
static PyObject *chain(PyObject *self, PyObject *args) {
    Py_ssize_t B, nj;
    PyObject *o[14];
    if (!PyArg_ParseTuple(args, "nnOOOOOOOOOOOOOO", &B, &nj, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7],
                          &o[8], &o[9], &o[10], &o[11], &o[12], &o[13]))
        return NULL;
    Buf buf[14];
    static const char *names[14] = {"theta", "axes", "bends", "scalars", "base", "rot", "pos", "w", "contacts", "e",
                                    "s", "c", "tip", "unused"};
    for (int i = 0; i < 14; i++)
        if (get(o[i], &buf[i], i >= 5, names[i]) < 0) { release(buf, i); return NULL; }
    const double *theta = D(0), *ax = D(1), *bd = D(2), *sc = D(3), *base = D(4);
    const Py_ssize_t n = nj + 1;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++)
        chain_one(nj, theta + i * nj, ax, bd, sc[0], sc[1], sc[2], base, D(5) + i * n * 9, D(6) + i * n * 3,
                  D(7) + i * nj * 3, D(8) + i * nj * 3, D(9) + i * nj * 3, D(10) + i * nj, D(11) + i * nj,
                  D(12) + i * 3);
    Py_END_ALLOW_THREADS
    release(buf, 14);
    Py_RETURN_NONE;
}

/* residual(n_samples, n_joints, theta, axes, bends, scalars[L, R, tip_arm, m_tip, mu], base, masses,
 *          hT, dT, g, F|None, M|None,
 *          tau, s, c, w, Q, gw, e, slope, factors|None, arm|None, fw|None, rot, pos, contacts, tip, first) */
static PyObject *residual(PyObject *self, PyObject *args) {
    Py_ssize_t B, nj;
    PyObject *o[27];
    if (!PyArg_ParseTuple(args, "nnOOOOOOOOOOOOOOOOOOOOOOOOOOO", &B, &nj, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5],
                          &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &o[12], &o[13], &o[14], &o[15], &o[16],
                          &o[17], &o[18], &o[19], &o[20], &o[21], &o[22], &o[23], &o[24], &o[25], &o[26]))
        return NULL;
    Buf buf[27];
    static const char *names[27] = {"theta", "axes", "bends", "scalars", "base", "masses", "hT", "dT", "g", "F",
                                    "M", "tau", "s", "c", "w", "Q", "gw", "e", "slope", "factors", "arm", "fw",
                                    "rot", "pos", "contacts", "tip", "first"};
    for (int i = 0; i < 27; i++)
        if (get(o[i], &buf[i], i >= 11, names[i]) < 0) { release(buf, i); return NULL; }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        Model m = model_of(nj, D(1), D(2), D(3), D(4), D(5), NULL, D(6), D(7), D(8), D(9), D(10), i);
        Terms t = terms_of(buf, 11, i, nj);
        residual_one(&m, D(0) + i * nj, &t);
    }
    Py_END_ALLOW_THREADS
    release(buf, 27);
    Py_RETURN_NONE;
}

/* jacobian(n_samples, n_joints, theta, g, F|None, M|None, scalars[mu], distal_mass, hT, dT,
 *          s, c, w, Q, gw, e, slope, factors|None, arm|None, fw|None, H) */
static PyObject *jacobian(PyObject *self, PyObject *args) {
    Py_ssize_t B, nj;
    PyObject *o[19];
    if (!PyArg_ParseTuple(args, "nnOOOOOOOOOOOOOOOOOOO", &B, &nj, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8], &o[9], &o[10], &o[11], &o[12], &o[13], &o[14], &o[15], &o[16], &o[17],
                          &o[18]))
        return NULL;
    Buf buf[19];
    static const char *names[19] = {"theta", "g", "F", "M", "scalars", "distal_mass", "hT", "dT", "s", "c", "w",
                                    "Q", "gw", "e", "slope", "factors", "arm", "fw", "H"};
    for (int i = 0; i < 19; i++)
        if (get(o[i], &buf[i], i == 18, names[i]) < 0) { release(buf, i); return NULL; }
    const double mu = D(4)[0];
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        const double sc[5] = {0.0, 0.0, 0.0, 0.0, mu};
        Model m = model_of(nj, NULL, NULL, sc, NULL, NULL, D(5), D(6), D(7), D(1), D(2), D(3), i);
        Terms t = {NULL, D(8) + i * nj, D(9) + i * nj, D(10) + i * nj * 3, D(11) + i * nj * 3, D(12) + i * nj * 3,
                   D(13) + i * nj * 3, D(14) + i * nj, D(15) ? D(15) + i * nj : NULL, D(16) ? D(16) + i * nj * 3 : NULL,
                   D(17) ? D(17) + i * nj * 3 : NULL, NULL, NULL, NULL, NULL, NULL};
        jacobian_one(&m, D(0) + i * nj, &t, D(18) + i * nj * nj);
    }
    Py_END_ALLOW_THREADS
    release(buf, 19);
    Py_RETURN_NONE;
}

/* ---- Newton's method for one sample (the single solve of solvers/newton.py) ------------------------------- */

/* Cholesky factor L (lower, row-major) of a symmetric positive definite A, and inv, the reciprocals of its
 * diagonal (col: n doubles of scratch); 0 on success, -1 if A is not. */
static int cholesky(Py_ssize_t n, const double *restrict A, double *restrict L, double *restrict col,
                    double *restrict inv) {
    /* column by column ("right-looking"): once column j is known, every entry below and right of it is
     * updated independently of the others (the processor overlaps them), where the row-by-row form waits on
     * each entry in turn; each entry takes the same subtractions in the same order, so the same bits */
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t j = 0; j <= i; j++) L[i * n + j] = A[i * n + j];
    for (Py_ssize_t j = 0; j < n; j++) {
        const double s = L[j * n + j];
        if (!(s > 0.0)) return -1;
        const double d = sqrt(s), r = 1.0 / d;          /* one division a column, then products */
        L[j * n + j] = d;
        inv[j] = r;
        for (Py_ssize_t i = j + 1; i < n; i++) col[i] = L[i * n + j] *= r;   /* (a copy in order: */
        for (Py_ssize_t i = j + 1; i < n; i++) {
            const double lij = col[i];
            double *Li = L + i * n;
            for (Py_ssize_t k = j + 1; k <= i; k++) Li[k] -= lij * col[k];   /* read so, 0.96 of the time) */
        }
    }
    return 0;
}

/* LU factors (in place of a copy of A, row-major) with partial pivoting; 0, or -1 for an exact zero pivot. */
static int lu(Py_ssize_t n, const double *A, double *LU, Py_ssize_t *piv) {
    memcpy(LU, A, (size_t)(n * n) * sizeof(double));
    for (Py_ssize_t k = 0; k < n; k++) {
        Py_ssize_t p = k;
        for (Py_ssize_t i = k + 1; i < n; i++) if (fabs(LU[i * n + k]) > fabs(LU[p * n + k])) p = i;
        piv[k] = p;
        if (LU[p * n + k] == 0.0) return -1;
        if (p != k)
            for (Py_ssize_t j = 0; j < n; j++) { double x = LU[k * n + j]; LU[k * n + j] = LU[p * n + j]; LU[p * n + j] = x; }
        for (Py_ssize_t i = k + 1; i < n; i++) {
            double f = LU[i * n + k] /= LU[k * n + k];
            for (Py_ssize_t j = k + 1; j < n; j++) LU[i * n + j] -= f * LU[k * n + j];
        }
    }
    return 0;
}

/* x = -A^-1 b from the factors (inv given: L L^T, inv the reciprocals of L's diagonal; else LU with pivots). */
static void minus_solve(Py_ssize_t n, const double *restrict inv, const double *restrict F, const Py_ssize_t *restrict piv,
                        const double *restrict b, double *restrict x) {
    for (Py_ssize_t i = 0; i < n; i++) x[i] = -b[i];
    if (inv) {
        for (Py_ssize_t k = 0; k < n; k++) {             /* L y = -b, column by column (as the factor) */
            const double xk = x[k] * inv[k];
            x[k] = xk;
            for (Py_ssize_t i = k + 1; i < n; i++) x[i] -= F[i * n + k] * xk;
        }
        for (Py_ssize_t i = n - 1; i >= 0; i--) {        /* L^T x = y, column by column */
            const double *Fi = F + i * n;
            const double xi = x[i] * inv[i];
            x[i] = xi;
            for (Py_ssize_t k = 0; k < i; k++) x[k] -= Fi[k] * xi;
        }
        return;
    }
    for (Py_ssize_t k = 0; k < n; k++)
        if (piv[k] != k) { double t = x[k]; x[k] = x[piv[k]]; x[piv[k]] = t; }
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *Fi = F + i * n;
        double xi = x[i];
        for (Py_ssize_t k = 0; k < i; k++) xi -= Fi[k] * x[k];
        x[i] = xi;
    }
    for (Py_ssize_t i = n - 1; i >= 0; i--) {
        const double *Fi = F + i * n;
        double xi = x[i];
        for (Py_ssize_t k = i + 1; k < n; k++) xi -= Fi[k] * x[k];
        x[i] = xi / Fi[i];
    }
}

static double max_abs(Py_ssize_t n, const double *x) {
    double m = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double a = fabs(x[i]);
        if (!(a <= m)) m = a;                            /* NaN propagates */
    }
    return m;
}

static double half_square(Py_ssize_t n, const double *x) {
    double s = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) s += x[i] * x[i];
    return 0.5 * s;
}

/* Terms of one sample in one block of memory (for the iterate and the candidate). */
static double *terms_alloc(Py_ssize_t nj, Terms *t, int fac, int force) {
    const Py_ssize_t n = nj + 1;
    double *mem = malloc((size_t)(5 * nj + 24 * nj + 12 * n + 3) * sizeof(double));   /* 5 of nj, 8 of 3 nj */
    if (!mem) return NULL;
    double *q = mem;
    t->tau = q; q += nj; t->s = q; q += nj; t->c = q; q += nj; t->slope = q; q += nj;
    t->fac = fac ? q : NULL; q += nj;
    t->w = q; q += 3 * nj; t->Q = q; q += 3 * nj; t->gw = q; q += 3 * nj; t->e = q; q += 3 * nj;
    t->con = q; q += 3 * nj; t->first = q; q += 3 * nj;
    t->arm = force ? q : NULL; q += 3 * nj; t->fw = force ? q : NULL; q += 3 * nj;
    t->rot = q; q += 9 * n; t->pos = q; q += 3 * n; t->tip = q;
    return mem;
}

static void terms_copy(Py_ssize_t nj, const Terms *from, Terms *to) {
    const Py_ssize_t n = nj + 1;
    double *const *dst[16] = {&to->tau, &to->s, &to->c, &to->w, &to->Q, &to->gw, &to->e, &to->slope, &to->fac,
                              &to->arm, &to->fw, &to->rot, &to->pos, &to->con, &to->tip, &to->first};
    double *const src[16] = {from->tau, from->s, from->c, from->w, from->Q, from->gw, from->e, from->slope, from->fac,
                             from->arm, from->fw, from->rot, from->pos, from->con, from->tip, from->first};
    const Py_ssize_t size[16] = {nj, nj, nj, 3 * nj, 3 * nj, 3 * nj, 3 * nj, nj, nj, 3 * nj, 3 * nj, 9 * n, 3 * n,
                                 3 * nj, 3, 3 * nj};
    for (int j = 0; j < 16; j++)
        if (*dst[j] && src[j]) memcpy(*dst[j], src[j], (size_t)size[j] * sizeof(double));
}

enum { CONVERGED = 0, NOT_CONVERGED = 1, FALLBACK = 2, NO_MEMORY = 3 };   /* (NO_MEMORY: of the callers) */

/* Newton's method on one sample: Newton steps backtracked on phi = |tau|^2 / 2, converged when the chord
 * step after a full step is within xtol, or a step is within final (that last step is taken too). The
 * same iteration as the batched solver's; where it would need the batched solver's other steps (H singular,
 * a step not finite, no descent of phi), it stops with FALLBACK at the iterate it has. */
typedef struct {
    Terms A, B;                 /* the iterate's and the candidate's terms */
    double *memA, *memB, *work;
    Py_ssize_t *piv;
} Scratch;

/* The working memory of newton_one for one robot's size (reused by every sample of a batch); 0, or -1 when
 * out of memory (then nothing is held). */
static int scratch_alloc(Py_ssize_t nj, int fac, int force, Scratch *s) {
    s->memA = terms_alloc(nj, &s->A, fac, force);
    s->memB = terms_alloc(nj, &s->B, fac, force);
    s->work = malloc((size_t)(nj * nj + 6 * nj) * sizeof(double));
    s->piv = malloc((size_t)nj * sizeof(Py_ssize_t));
    if (s->memA && s->memB && s->work && s->piv) return 0;
    free(s->memA); free(s->memB); free(s->work); free(s->piv);
    return -1;
}

static void scratch_free(Scratch *s) { free(s->memA); free(s->memB); free(s->work); free(s->piv); }

/* ... with the scratch memory of scratch_alloc (made with out's friction factors and tip force or without), and
 * every term at the end copied into out (all_terms), or only the tip point. */
static int newton_one(const Model *m, double *theta, const double *opt, Terms *out, int all_terms, double *H,
                      double *info, Scratch *sc) {
    const Py_ssize_t nj = m->nj;
    const double xtol = opt[0], final = opt[1], limit = opt[5];
    const long max_it = (long)opt[2], max_bt = (long)opt[3];
    const int symmetric = opt[4] != 0.0;
    Py_ssize_t *piv = sc->piv;
    int status = NOT_CONVERGED, chol = 0;
    long it = 0;
    double last_step = 0.0;
    double *Fac = sc->work, *p = Fac + nj * nj, *cand = p + nj, *nxt = cand + nj, *last = nxt + nj, *inv = last + nj,
           *col = inv + nj;
    Terms *cur = &sc->A, *trial = &sc->B, *swap;
    residual_one(m, theta, cur);
    for (it = 1; it <= max_it; it++) {
        jacobian_one(m, theta, cur, H);
        chol = symmetric && cholesky(nj, H, Fac, col, inv) == 0;
        if (!chol && lu(nj, H, Fac, piv) != 0) { status = FALLBACK; goto end; }
        minus_solve(nj, chol ? inv : NULL, Fac, piv, cur->tau, p);
        double step = max_abs(nj, p);
        if (!isfinite(step)) { status = FALLBACK; goto end; }
        if (step <= final) { memcpy(last, p, (size_t)nj * sizeof(double)); status = CONVERGED; goto done; }
        double alpha = 1.0;
        if (!(step <= 0.95 * (limit - max_abs(nj, theta)))) {
            double room = INFINITY;
            for (Py_ssize_t k = 0; k < nj; k++) {
                double r = (p[k] > 0 ? limit - theta[k] : limit + theta[k]) / fmax(fabs(p[k]), 1e-300);
                if (r < room) room = r;
            }
            alpha = fmin(1.0, 0.95 * room);
        }
        double phi0 = half_square(nj, cur->tau);
        long attempt;
        for (attempt = 0; attempt < max_bt; attempt++) {
            for (Py_ssize_t k = 0; k < nj; k++) cand[k] = theta[k] + alpha * p[k];
            residual_one(m, cand, trial);
            double phi = half_square(nj, trial->tau);
            if (isfinite(phi) && phi <= (1.0 - 1e-4 * alpha) * phi0) break;
            alpha *= 0.5;
        }
        if (attempt == max_bt) { status = FALLBACK; goto end; }   /* a local minimum of phi: descend V instead */
        memcpy(theta, cand, (size_t)nj * sizeof(double));
        swap = cur; cur = trial; trial = swap;
        if (attempt == 0 && alpha == 1.0) {
            minus_solve(nj, chol ? inv : NULL, Fac, piv, cur->tau, nxt);
            if (max_abs(nj, nxt) <= xtol) { memcpy(last, nxt, (size_t)nj * sizeof(double)); status = CONVERGED; goto done; }
        }
    }
    it = max_it;
    status = NOT_CONVERGED;
    goto end;
done:                                                      /* take the last (tiny) step too: one more residual */
    for (Py_ssize_t k = 0; k < nj; k++) theta[k] += last[k];
    residual_one(m, theta, trial);
    swap = cur; cur = trial; trial = swap;
    last_step = max_abs(nj, last);
    /* H at the answer itself, not at the iterate before the last steps: the stability test and the input
     * sensitivity (covariance, predictor) read it, and the batched path evaluates it there too */
    jacobian_one(m, theta, cur, H);
    chol = symmetric && cholesky(nj, H, Fac, col, inv) == 0;
end:
    if (all_terms) terms_copy(nj, cur, out);
    else memcpy(out->tip, cur->tip, 3 * sizeof(double));
    info[0] = status; info[1] = (double)it; info[2] = chol; info[3] = last_step;
    info[4] = max_abs(nj, cur->tau);
    return status;
}

/* newton_batch(n_samples, n_joints, theta (n, nj; in: starts, out: results), axes, bends, scalars, base, masses,
 *              distal_mass, hT (n, nj), dT (n, nj), g (n, 3), F (n, 3)|None, M (n, 3)|None, xtol, final,
 *              max_iterations, max_backtracks, symmetric, limit, info (n, 5), tips (n, 3), H (n, nj, nj))
 * Newton's method on every sample in turn; info per sample as newton's (status, iterations, cholesky,
 * last_step, max |tau|), tips the tip point at the result. */
static PyObject *newton_batch(PyObject *self, PyObject *args) {
    Py_ssize_t B, nj;
    PyObject *o[15];
    double opt[6];
    if (!PyArg_ParseTuple(args, "nnOOOOOOOOOOOOddddddOOO", &B, &nj, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5],
                          &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &opt[0], &opt[1], &opt[2], &opt[3], &opt[4],
                          &opt[5], &o[12], &o[13], &o[14]))
        return NULL;
    Buf buf[15];
    static const char *names[15] = {"theta", "axes", "bends", "scalars", "base", "masses", "distal_mass", "hT",
                                    "dT", "g", "F", "M", "info", "tips", "H"};
    for (int i = 0; i < 15; i++)
        if (get(o[i], &buf[i], i == 0 || i >= 12, names[i]) < 0) { release(buf, i); return NULL; }
    Scratch sc;                                          /* one working memory for every row */
    if (scratch_alloc(nj, D(3)[4] != 0.0, D(10) != NULL, &sc) < 0) { release(buf, 15); return PyErr_NoMemory(); }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        double *th = D(0) + i * nj, *info = D(12) + 5 * i;
        if (!(max_abs(nj, th) < opt[5])) { info[0] = 4; continue; }
        Model m = model_of(nj, D(1), D(2), D(3), D(4), D(5), D(6), D(7), D(8), D(9), D(10), D(11), i);
        Terms tip = {0};
        tip.tip = D(13) + 3 * i;                         /* of the terms at the end, only the tip point */
        newton_one(&m, th, opt, &tip, 0, D(14) + i * nj * nj, info, &sc);
    }
    Py_END_ALLOW_THREADS
    scratch_free(&sc);
    release(buf, 15);
    Py_RETURN_NONE;
}

/* ---- small helpers of the same loops: rotations to quaternions, a linear solve ------------------------------ */

/* The unit quaternion (x, y, z, w), w >= 0, of one rotation matrix m (3, 3), by Shepperd's method. */
static void quaternion_of(const double *m, double *q) {
    static const int table[4][4] = {{3, 4, 5, 7}, {4, 3, 6, 8}, {5, 6, 3, 9}, {7, 8, 9, 3}};
    double v[10] = {1.0 + m[0] - m[4] - m[8], 1.0 - m[0] + m[4] - m[8], 1.0 - m[0] - m[4] + m[8],
                    1.0 + m[0] + m[4] + m[8], m[1] + m[3], m[2] + m[6], m[5] + m[7], m[7] - m[5], m[2] - m[6],
                    m[3] - m[1]};                        /* 4 q_x^2 .. 4 q_w^2, 4 xy, 4 xz, 4 yz, 4 xw, 4 yw, 4 zw */
    int big = 0;
    for (int j = 1; j < 4; j++) if (v[j] > v[big]) big = j;
    v[3] = v[big];                                       /* s^2 / 4 */
    double s = 2.0 * sqrt(v[3]);
    for (int j = 0; j < 4; j++) q[j] = v[table[big][j]] / s;
    double sign = q[3] < 0.0 ? -1.0 : 1.0, norm = 0.0;
    for (int j = 0; j < 4; j++) { q[j] *= sign; norm += q[j] * q[j]; }
    norm = sqrt(norm);
    for (int j = 0; j < 4; j++) q[j] /= norm;
}

/* quaternions(n, R (n, 3, 3), q (n, 4)): unit (x, y, z, w), w >= 0, by Shepperd's method (geometry.py). */
static PyObject *quaternions(PyObject *self, PyObject *args) {
    Py_ssize_t n;
    PyObject *o[2];
    if (!PyArg_ParseTuple(args, "nOO", &n, &o[0], &o[1])) return NULL;
    Buf buf[2];
    if (get(o[0], &buf[0], 0, "R") < 0) return NULL;
    if (get(o[1], &buf[1], 1, "q") < 0) { release(buf, 1); return NULL; }
    if (n < 0 || need(&buf[0], 9 * n, "R") < 0 || need(&buf[1], 4 * n, "q") < 0) { release(buf, 2); return NULL; }
    for (Py_ssize_t i = 0; i < n; i++) quaternion_of(D(0) + 9 * i, D(1) + 4 * i);
    release(buf, 2);
    Py_RETURN_NONE;
}

/* newton_sample(n_joints, n_cables, cold, theta (nj; in: start unless cold, out: result), robot, T (nc), g (3),
 *               F (3)|None, M (3)|None, mu, xtol, final, max_iterations, max_backtracks, limit, out)
 * -> (status, iterations, cholesky, last_step, max |tau|), as newton's, for one sample given by its tensions.
 * robot: the packed constants of one robot, axes (nj, 3), bends (nj, 3), scalars [L, R, tip_arm, m_tip],
 * base (3), masses (nj + 1), distal_mass (nj), hole_heights (nj, nc), hole_offsets (nj, nc) (equations.py,
 * _SampleLayout, packs them). out, in this order: H (nj, nj), hT (nj), dT (nj), the backbone (nj + 3, 3) (base
 * origin, link centres, tip), its orientations (nj + 3, 4) (identity, the links', the tip's = the last link's),
 * then the terms of newton in their order (tau .. tip, first; factors only with mu, arm and fw only with F).
 * hT_k = sum_j h_kj T_j and dT_k = sum_j d_kj T_j, summed over the cables in order. */
static PyObject *newton_sample(PyObject *self, PyObject *args) {
    Py_ssize_t nj, nc;
    int cold;
    PyObject *o[7];
    double mu, opt[6];
    if (!PyArg_ParseTuple(args, "nnpOOOOOOddddddO", &nj, &nc, &cold, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &mu,
                          &opt[0], &opt[1], &opt[2], &opt[3], &opt[5], &o[6]))
        return NULL;
    Buf buf[7];
    static const char *names[7] = {"theta", "robot", "T", "g", "F", "M", "out"};
    for (int i = 0; i < 7; i++)
        if (get(o[i], &buf[i], i == 0 || i == 6, names[i]) < 0) { release(buf, i); return NULL; }
    const Py_ssize_t n = nj + 1, force = buf[4].b.buf != NULL;
    const Py_ssize_t robot_size = 6 * nj + 4 + 3 + n + nj + 2 * nj * nc;
    const Py_ssize_t out_size = nj * nj + 2 * nj + 7 * (nj + 3) + 22 * nj + (mu != 0.0 ? nj : 0) +
                                (force ? 6 * nj : 0) + 12 * n + 3;
    if (nj < 1 || nc < 0 || need(&buf[0], nj, "theta") < 0 || need(&buf[1], robot_size, "robot") < 0 ||
        need(&buf[2], nc, "T") < 0 || need(&buf[3], 3, "g") < 0 || (force && need(&buf[4], 3, "F") < 0) ||
        (buf[5].b.buf && need(&buf[5], 3, "M") < 0) || need(&buf[6], out_size, "out") < 0) {
        release(buf, 7);
        return NULL;
    }
    int status;
    double info[5] = {0.0, 0.0, 0.0, 0.0, NAN};
    Py_BEGIN_ALLOW_THREADS
    const double *r = D(1), *T = D(2);
    const double *ax = r, *bd = r + 3 * nj, *sc4 = r + 6 * nj, *base = sc4 + 4, *mass = base + 3, *dm = mass + n,
                 *heights = dm + nj, *offsets = heights + nj * nc;
    double *H = D(6), *hT = H + nj * nj, *dT = hT + nj, *bb = dT + nj, *pq = bb + 3 * (nj + 3), *q = pq + 4 * (nj + 3);
    for (Py_ssize_t k = 0; k < nj; k++) {
        double h = 0.0, d = 0.0;
        for (Py_ssize_t j = 0; j < nc; j++) { h += heights[k * nc + j] * T[j]; d += offsets[k * nc + j] * T[j]; }
        hT[k] = h; dT[k] = d;
    }
    Terms t;
    t.tau = q; q += nj; t.s = q; q += nj; t.c = q; q += nj; t.w = q; q += 3 * nj; t.Q = q; q += 3 * nj;
    t.gw = q; q += 3 * nj; t.e = q; q += 3 * nj; t.slope = q; q += nj;
    t.fac = mu != 0.0 ? q : NULL; q += mu != 0.0 ? nj : 0;
    t.arm = force ? q : NULL; q += force ? 3 * nj : 0; t.fw = force ? q : NULL; q += force ? 3 * nj : 0;
    t.rot = q; q += 9 * n; t.pos = q; q += 3 * n; t.con = q; q += 3 * nj; t.tip = q; q += 3; t.first = q;
    const double sc[5] = {sc4[0], sc4[1], sc4[2], sc4[3], mu};
    Model m = {nj, ax, bd, base, mass, dm, sc[0], sc[1], sc[2], sc[3], sc[4], hT, dT, D(3), D(4), D(5)};
    double *theta = D(0);
    opt[4] = mu == 0.0 && D(5) == NULL;                       /* symmetric: no friction, no tip moment */
    if (cold) {
        const double bound = 0.95 * opt[5];
        for (Py_ssize_t k = 0; k < nj; k++) theta[k] = fmin(fmax(2.0 * atan2(dT[k], hT[k]), -bound), bound);
    }
    Scratch mem;
    if (!(max_abs(nj, theta) < opt[5])) {
        status = 4;
    } else if (scratch_alloc(nj, mu != 0.0, force, &mem) < 0) {
        status = NO_MEMORY;
    } else {
        status = newton_one(&m, theta, opt, &t, 1, H, info, &mem);
        scratch_free(&mem);
        if (status == CONVERGED) {
            for (int j = 0; j < 3; j++) bb[j] = 0.0;
            memcpy(bb + 3, t.pos, (size_t)(3 * n) * sizeof(double));
            memcpy(bb + 3 * (n + 1), t.tip, 3 * sizeof(double));
            pq[0] = pq[1] = pq[2] = 0.0; pq[3] = 1.0;
            for (Py_ssize_t k = 0; k < n; k++) quaternion_of(t.rot + 9 * k, pq + 4 * (k + 1));
            memcpy(pq + 4 * (n + 1), pq + 4 * n, 4 * sizeof(double));
        }
    }
    Py_END_ALLOW_THREADS
    release(buf, 7);
    if (status == NO_MEMORY) return PyErr_NoMemory();
    return Py_BuildValue("(iiidd)", status, (int)info[1], (int)info[2], info[3], info[4]);
}

/* sensitivity(n_samples, n_joints, n_cables, s, c, w, Q, factors|None, H, hole_heights, hole_offsets, active, A,
 *             tip|None, contacts|None, sigma|None, D, cov|None) -> bool (False: an H is singular)
 * The input sensitivity and the tip covariance of analysis/uncertainty.py (which documents them), per sample:
 * d tau/d u = [(s_k h_kj - c_k d_kj) a_k active_j | -(w_k x Q_k) A], D = -H^-1 d tau/d u (n_joints, n_cables + 3);
 * with tip, contacts and sigma (n_cables + 3, n_cables + 3), J = [w_k x (tip - c_k); w_k] (6, n_joints) and
 * cov = sym(J D sigma D^T J^T) (6, 6). Per-sample arrays are rows; hole_heights, hole_offsets (nj, nc) the
 * robot's; A (3, 3) per sample: d g_base / d delta. */
static PyObject *sensitivity(PyObject *self, PyObject *args) {
    Py_ssize_t B, nj, nc;
    PyObject *o[15];
    if (!PyArg_ParseTuple(args, "nnnOOOOOOOOOOOOOOO", &B, &nj, &nc, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8], &o[9], &o[10], &o[11], &o[12], &o[13], &o[14]))
        return NULL;
    Buf buf[15];
    static const char *names[15] = {"s", "c", "w", "Q", "factors", "H", "hole_heights", "hole_offsets", "active", "A",
                                    "tip", "contacts", "sigma", "D", "cov"};
    for (int i = 0; i < 15; i++)
        if (get(o[i], &buf[i], i >= 13, names[i]) < 0) { release(buf, i); return NULL; }
    const Py_ssize_t nu = nc + 3;
    const int with_cov = buf[14].b.buf != NULL;
    if (B < 0 || nj < 1 || nc < 0 || need(&buf[0], B * nj, "s") < 0 || need(&buf[1], B * nj, "c") < 0 ||
        need(&buf[2], 3 * B * nj, "w") < 0 || need(&buf[3], 3 * B * nj, "Q") < 0 ||
        (buf[4].b.buf && need(&buf[4], B * nj, "factors") < 0) || need(&buf[5], B * nj * nj, "H") < 0 ||
        need(&buf[6], nj * nc, "hole_heights") < 0 || need(&buf[7], nj * nc, "hole_offsets") < 0 ||
        need(&buf[8], B * nc, "active") < 0 || need(&buf[9], 9 * B, "A") < 0 || need(&buf[13], B * nj * nu, "D") < 0 ||
        (with_cov && (!buf[10].b.buf || !buf[11].b.buf || !buf[12].b.buf || need(&buf[10], 3 * B, "tip") < 0 ||
                      need(&buf[11], 3 * B * nj, "contacts") < 0 || need(&buf[12], B * nu * nu, "sigma") < 0 ||
                      need(&buf[14], 36 * B, "cov") < 0))) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "cov needs tip, contacts and sigma");
        release(buf, 15);
        return NULL;
    }
    double *LU = malloc((size_t)(nj * nj + nj * nu + 2 * nj + 6 * nj + 12 * nu) * sizeof(double));
    Py_ssize_t *piv = malloc((size_t)nj * sizeof(Py_ssize_t));
    int ok = 1;
    if (LU && piv) {
        Py_BEGIN_ALLOW_THREADS
        double *M = LU + nj * nj, *b = M + nj * nu, *x = b + nj, *J = x + nj, *JD = J + 6 * nj, *JDS = JD + 6 * nu;
        const double *hh = D(6), *ho = D(7);
        for (Py_ssize_t i = 0; i < B && ok; i++) {
            const double *si = D(0) + i * nj, *ci = D(1) + i * nj, *wi = D(2) + 3 * i * nj, *Qi = D(3) + 3 * i * nj;
            const double *fi = buf[4].b.buf ? D(4) + i * nj : NULL, *act = D(8) + i * nc, *A = D(9) + 9 * i;
            double *Di = D(13) + i * nj * nu;
            for (Py_ssize_t k = 0; k < nj; k++) {          /* d tau / d u (nj, nu) */
                double f = fi ? fi[k] : 1.0;
                for (Py_ssize_t j = 0; j < nc; j++)
                    M[k * nu + j] = (si[k] * hh[k * nc + j] - ci[k] * ho[k * nc + j]) * f * act[j];
                double gj[3];
                cross3(wi + 3 * k, Qi + 3 * k, gj);
                for (int m = 0; m < 3; m++)
                    M[k * nu + nc + m] = -(gj[0] * A[m] + gj[1] * A[3 + m] + gj[2] * A[6 + m]);
            }
            if (lu(nj, D(5) + i * nj * nj, LU, piv) != 0) { ok = 0; break; }
            for (Py_ssize_t col = 0; col < nu; col++) {    /* D = -H^-1 d tau/d u, a column at a time */
                for (Py_ssize_t k = 0; k < nj; k++) b[k] = M[k * nu + col];
                minus_solve(nj, NULL, LU, piv, b, x);
                for (Py_ssize_t k = 0; k < nj; k++) Di[k * nu + col] = x[k];
            }
            if (!with_cov) continue;
            const double *tip = D(10) + 3 * i, *con = D(11) + 3 * i * nj, *S = D(12) + i * nu * nu;
            for (Py_ssize_t k = 0; k < nj; k++) {          /* J (6, nj): w_k x (tip - c_k) and w_k */
                double arm[3] = {tip[0] - con[3 * k], tip[1] - con[3 * k + 1], tip[2] - con[3 * k + 2]}, lin[3];
                cross3(wi + 3 * k, arm, lin);
                for (int r = 0; r < 3; r++) { J[r * nj + k] = lin[r]; J[(r + 3) * nj + k] = wi[3 * k + r]; }
            }
            for (int r = 0; r < 6; r++)                    /* JD = J D (6, nu) */
                for (Py_ssize_t col = 0; col < nu; col++) {
                    double acc = 0.0;
                    for (Py_ssize_t k = 0; k < nj; k++) acc += J[r * nj + k] * Di[k * nu + col];
                    JD[r * nu + col] = acc;
                }
            for (int r = 0; r < 6; r++)                    /* JDS = JD sigma (6, nu) */
                for (Py_ssize_t col = 0; col < nu; col++) {
                    double acc = 0.0;
                    for (Py_ssize_t l = 0; l < nu; l++) acc += JD[r * nu + l] * S[l * nu + col];
                    JDS[r * nu + col] = acc;
                }
            double *C = D(14) + 36 * i;
            for (int r = 0; r < 6; r++)                    /* C = JDS JD^T, made symmetric */
                for (int q = 0; q < 6; q++) {
                    double acc = 0.0;
                    for (Py_ssize_t l = 0; l < nu; l++) acc += JDS[r * nu + l] * JD[q * nu + l];
                    C[r * 6 + q] = acc;
                }
            for (int r = 0; r < 6; r++)
                for (int q = 0; q < r; q++) C[r * 6 + q] = C[q * 6 + r] = 0.5 * (C[r * 6 + q] + C[q * 6 + r]);
        }
        Py_END_ALLOW_THREADS
    }
    int no_memory = !LU || !piv;
    free(LU); free(piv);
    release(buf, 15);
    if (no_memory) return PyErr_NoMemory();
    return PyBool_FromLong(ok);
}

static PyMethodDef methods[] = {
    {"sensitivity", sensitivity, METH_VARARGS, "The input sensitivity and the tip covariance (see uncertainty.py)."},
    {"newton_sample", newton_sample, METH_VARARGS, "Newton's method on one sample from its tensions (see equations.py)."},
    {"chain", chain, METH_VARARGS, "The chain of a batch of joint-angle vectors (see kinematics.py)."},
    {"residual", residual, METH_VARARGS, "The chain and the joint residuals of a batch (see equations.py)."},
    {"newton_batch", newton_batch, METH_VARARGS, "Newton's method on every sample of a batch, in turn."},
    {"quaternions", quaternions, METH_VARARGS, "Unit quaternions of rotation matrices (see geometry.py)."},
    {"jacobian", jacobian, METH_VARARGS, "d tau / d theta of a batch from the residual's terms (see equations.py)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "kernel",
                                    "The compiled model of snake_statics_core.model (kinematics, equations).", -1,
                                    methods};

PyMODINIT_FUNC PyInit_kernel(void) { return PyModule_Create(&module); }
