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

static void release(Buf *x, int n) { for (int i = 0; i < n; i++) if (x[i].used) PyBuffer_Release(&x[i].b); }

#define D(i) ((double *)buf[i].b.buf)

static inline void cross3(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline void matvec(const double *Rm, const double *v, double *o) {       /* o = Rm v, Rm row-major */
    for (int i = 0; i < 3; i++) o[i] = Rm[3 * i] * v[0] + Rm[3 * i + 1] * v[1] + Rm[3 * i + 2] * v[2];
}

/* The chain of one sample: link orientations Ri (n_links, 3, 3), centres pi (n_links, 3), rolling axes wi,
 * contact points ci and their rates ei (n_joints, 3), half-angle sines si and cosines cci, the tip ti. */
static void chain_one(Py_ssize_t nj, const double *th, const double *ax, const double *bd, double L, double R,
                      double tip_arm, const double *base, double *Ri, double *pi, double *wi, double *ci,
                      double *ei, double *si, double *cci, double *ti) {
    memset(Ri, 0, 9 * sizeof(double));
    Ri[0] = Ri[4] = Ri[8] = 1.0;                     /* Eq. (18) */
    pi[0] = base[0]; pi[1] = base[1]; pi[2] = base[2];
    for (Py_ssize_t k = 0; k < nj; k++) {
        const double *a = ax + 3 * k, *b = bd + 3 * k, *Rk = Ri + 9 * k;
        double sh = sin(0.5 * th[k]), ch = cos(0.5 * th[k]);
        si[k] = sh; cci[k] = ch;
        double rho = (L - 2.0 * R) * ch + 2.0 * R;              /* Eq. (19) */
        double nl[3] = {sh * b[0], sh * b[1], sh * b[2] + ch};       /* n = s b + c z (b in x-y) */
        double u[3] = {rho * nl[0], rho * nl[1], rho * nl[2]};
        double v[3] = {R * nl[0], R * nl[1], (L / 2.0 - R) + R * nl[2]};
        double el[3] = {0.5 * R * ch * b[0], 0.5 * R * ch * b[1], 0.5 * R * (ch * b[2] - sh)};
        double uw[3], vw[3];
        matvec(Rk, u, uw); matvec(Rk, v, vw); matvec(Rk, el, ei + 3 * k); matvec(Rk, a, wi + 3 * k);
        for (int j = 0; j < 3; j++) {
        pi[3 * (k + 1) + j] = pi[3 * k + j] + uw[j];
        ci[3 * k + j] = pi[3 * k + j] + vw[j];
        }
        /* Rot(a, theta) = I + sin(theta) K + (1 - cos(theta)) K^2, K = [a]_x, K^2 = a a^T - I */
        double st = 2.0 * sh * ch, omc = 2.0 * sh * sh;
        double K[9] = {0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0}, Rot[9];
        for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++)
            Rot[3 * r + q] = (r == q) + st * K[3 * r + q] + omc * (a[r] * a[q] - (r == q));
        double *Rn = Ri + 9 * (k + 1);                   /* R_{k+1} = R_k Rot, Eq. (20) */
        for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++)
            Rn[3 * r + q] = Rk[3 * r] * Rot[q] + Rk[3 * r + 1] * Rot[3 + q] + Rk[3 * r + 2] * Rot[6 + q];
    }
    const double *Rl = Ri + 9 * nj;
    for (int j = 0; j < 3; j++) ti[j] = pi[3 * nj + j] + tip_arm * Rl[3 * j + 2];  /* the tip */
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
 *          tau, s, c, w, Q, gw, e, slope, factors|None, arm|None, fw|None, rot, pos, contacts, tip) */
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
    const double *theta = D(0), *ax = D(1), *bd = D(2), *sc = D(3), *base = D(4), *mass = D(5);
    const double *hT = D(6), *dT = D(7), *g = D(8), *F = D(9), *Mm = D(10);
    double *tau = D(11), *s = D(12), *c = D(13), *w = D(14), *Q = D(15), *gw = D(16), *e = D(17);
    double *slope = D(18), *fac = D(19), *arm = D(20), *fw = D(21), *rot = D(22), *pos = D(23);
    double *con = D(24), *tip = D(25), *first = D(26);
    const double L = sc[0], R = sc[1], tip_arm = sc[2], m_tip = sc[3], mu = sc[4];
    const Py_ssize_t n = nj + 1;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        const double *th = theta + i * nj;
        double *Ri = rot + i * n * 9, *pi = pos + i * n * 3, *wi = w + i * nj * 3, *ci = con + i * nj * 3;
        double *ei = e + i * nj * 3, *si = s + i * nj, *cci = c + i * nj, *Qi = Q + i * nj * 3;
        double *gwi = gw + i * nj * 3, *ti = tip + i * 3, *fi = first + i * nj * 3;
        const double *gi = g + i * 3;
        chain_one(nj, th, ax, bd, L, R, tip_arm, base, Ri, pi, wi, ci, ei, si, cci, ti);
        /* first moment of the distal masses, sum_{i>k} m_i p_i (+ the tip mass), and Q_k = first_k - m_k c_k */
        double acc[3] = {m_tip * ti[0], m_tip * ti[1], m_tip * ti[2]}, macc = m_tip;
        for (Py_ssize_t k = nj - 1; k >= 0; k--) {
            double m = mass[k + 1];
            for (int j = 0; j < 3; j++) acc[j] += m * pi[3 * (k + 1) + j];
            macc += m;
            for (int j = 0; j < 3; j++) { fi[3 * k + j] = acc[j]; Qi[3 * k + j] = acc[j] - macc * ci[3 * k + j]; }
        }
        double wrap = 0.0;
        for (Py_ssize_t k = 0; k < nj; k++) {
            double sl = si[k] * hT[i * nj + k] - cci[k] * dT[i * nj + k];  /* Eqs. (1)-(4) */
            slope[i * nj + k] = sl;
            double t = sl;
            if (fac) {
                double f = exp(-mu * wrap);
                fac[i * nj + k] = f;
                t = sl * f;
                wrap += fabs(th[k]);
            }
            double *gwk = gwi + 3 * k;
            cross3(gi, wi + 3 * k, gwk);                                      /* g x w_k */
            t -= dot3(Qi + 3 * k, gwk);                                       /* Eq. (16) */
            if (F) {
                const double *Fi = F + i * 3;
                double *ak = arm + i * nj * 3 + 3 * k, *fk = fw + i * nj * 3 + 3 * k;
                for (int j = 0; j < 3; j++) ak[j] = ti[j] - ci[3 * k + j];
                cross3(Fi, wi + 3 * k, fk);                                    /* F x w_k */
                t -= dot3(ak, fk);
            }
            if (Mm) t -= dot3(wi + 3 * k, Mm + i * 3);
            tau[i * nj + k] = t;
        }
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
    const double *theta = D(0), *g = D(1), *F = D(2), *Mm = D(3), mu = D(4)[0], *dm = D(5), *hT = D(6), *dT = D(7);
    const double *s = D(8), *c = D(9), *w = D(10), *Q = D(11), *gw = D(12), *e = D(13), *slope = D(14);
    const double *fac = D(15), *arm = D(16), *fw = D(17);
    double *H = D(18);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        const double *wi = w + i * nj * 3, *Qi = Q + i * nj * 3, *gi = g + i * 3;
        double *Hi = H + i * nj * nj;
        for (Py_ssize_t l = 0; l < nj; l++) {
            const double *wl = wi + 3 * l, *Ql = Qi + 3 * l;
            double wg = dot3(wl, gi), Qg = dot3(Ql, gi), wF = 0.0, aF = 0.0;
            const double *al = NULL;
            if (F) { al = arm + i * nj * 3 + 3 * l; wF = dot3(wl, F + i * 3); aF = dot3(al, F + i * 3); }
            for (Py_ssize_t k = 0; k <= l; k++) {      /* H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g), l >= k */
                const double *wk = wi + 3 * k;
                double ww = dot3(wk, wl);
                double h = -dot3(wk, Ql) * wg + ww * Qg;
                if (F) h += -dot3(wk, al) * wF + ww * aF;                    /* the tip force: a unit mass at the tip */
                Hi[k * nj + l] = h;
                Hi[l * nj + k] = h;
            }
        }
        if (Mm) {                                       /* d w_k/d theta_l = w_l x w_k (l < k): -w_k . (M x w_l) */
            const double *Mi = Mm + i * 3;
            for (Py_ssize_t l = 0; l < nj; l++) {
                double mw[3];
                cross3(Mi, wi + 3 * l, mw);
                for (Py_ssize_t k = l + 1; k < nj; k++) Hi[k * nj + l] -= dot3(wi + 3 * k, mw);
            }
        }
        for (Py_ssize_t k = 0; k < nj; k++) {
            double curv = 0.5 * (s[i * nj + k] * dT[i * nj + k] + c[i * nj + k] * hT[i * nj + k]);
            if (fac) {
                curv *= fac[i * nj + k];
                double st = slope[i * nj + k] * fac[i * nj + k];
                for (Py_ssize_t l = 0; l < k; l++) {     /* d a_k/d theta_l = -mu sign(theta_l) a_k, l < k */
                    double th = theta[i * nj + l];
                    double sg = (th > 0.0) - (th < 0.0);
                    Hi[k * nj + l] += st * (-mu * sg);
                }
            }
            double d = dm[k] * dot3(e + i * nj * 3 + 3 * k, gw + i * nj * 3 + 3 * k) + curv;
            if (F) d += dot3(e + i * nj * 3 + 3 * k, fw + i * nj * 3 + 3 * k);
            Hi[k * nj + k] += d;
        }
    }
    Py_END_ALLOW_THREADS
    release(buf, 19);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"chain", chain, METH_VARARGS, "The chain of a batch of joint-angle vectors (see kinematics.py)."},
    {"residual", residual, METH_VARARGS, "The chain and the joint residuals of a batch (see equations.py)."},
    {"jacobian", jacobian, METH_VARARGS, "d tau / d theta of a batch from the residual's terms (see equations.py)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "kernel",
                                    "The compiled model of snake_statics_core.model (kinematics, equations).", -1,
                                    methods};

PyMODINIT_FUNC PyInit_kernel(void) { return PyModule_Create(&module); }
