/* The model, compiled: the chain (Eqs. 18-20), the joint residuals (Eq. 16) and their Jacobian, the
 * potential, the backbone's poses, and the tip and tension Jacobians read off the chain. The formulas,
 * symbols and equation numbers are those of snake_statics_core/model (kinematics.py, equations.py), which
 * document them and are the thin wrappers of these functions: this is their one implementation.
 * Every function works on one sample; the module's entry points (module.c) loop over the rows. */
#include <math.h>
#include <string.h>

#include "engine.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

const FieldSpec BLOCK_FIELDS[N_FIELDS] = BLOCK_FIELDS_TABLE;

idx field_size(int field, idx nj) {
    const FieldSpec *f = &BLOCK_FIELDS[field];
    idx size = 1;
    for (int d = 0; d < f->ndim; d++) {
        int dim = f->dims[d];
        size *= dim == DIM_NJ ? nj : dim == DIM_N ? nj + 1 : dim == DIM_NJ3 ? nj + 3 : dim;
    }
    return size;
}

idx block_size(idx nj) {
    idx size = 0;
    for (int i = 0; i < N_FIELDS; i++) size += field_size(i, nj);
    return size;
}

Layout layout_of(idx nj) {
    Layout lay;
    lay.nj = nj;
    lay.size = 0;
    for (int i = 0; i < N_FIELDS; i++) { lay.offset[i] = lay.size; lay.size += field_size(i, nj); }
    return lay;
}

Block block_at(double *base, const Layout *lay) {
    double *p[N_FIELDS];
    for (int i = 0; i < N_FIELDS; i++) p[i] = base + lay->offset[i];
    Block b = {p[F_H], p[F_HT], p[F_DT], p[F_BACKBONE], p[F_PATH], p[F_TAU], p[F_S], p[F_C], p[F_W], p[F_Q],
               p[F_GW], p[F_E], p[F_SLOPE], p[F_FACTORS], p[F_TIP_ARM], p[F_FW], p[F_ROTATIONS], p[F_POSITIONS],
               p[F_CONTACTS], p[F_TIP], p[F_FIRST]};
    return b;
}

static inline void cross3(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* hT_k = sum_j h_kj T_j and dT_k = sum_j d_kj T_j, summed over the cables in their order (Eqs. (1)-(4)). */
void tension_sums(const Robot *r, const double *T, double *hT, double *dT) {
    const idx nj = r->nj, nc = r->nc;
    for (idx k = 0; k < nj; k++) {
        double h = 0.0, d = 0.0;
        for (idx j = 0; j < nc; j++) { h += r->heights[k * nc + j] * T[j]; d += r->offsets[k * nc + j] * T[j]; }
        hT[k] = h; dT[k] = d;
    }
}

/* The shape without gravity, per joint in closed form: tan(theta_k / 2) = dT_k / hT_k (Eqs. (1)-(4)), clipped
 * to +-bound. */
void cold_start(const Robot *r, const double *hT, const double *dT, double bound, double *theta) {
    for (idx k = 0; k < r->nj; k++) theta[k] = fmin(fmax(2.0 * atan2(dT[k], hT[k]), -bound), bound);
}

/* The root x in (-pi/4, pi/4) of A sin x + B cos x + C = 0 nearest guess (Eq. (16) in the half angle), or NAN. */
static double half_angle_root(double A, double B, double C, double guess) {
    const double rho = hypot(A, B);
    if (rho == 0.0 || fabs(C) > rho) return NAN;
    const double phi = atan2(B, A);                       /* A sin x + B cos x = rho sin(x + phi) */
    const double s = asin(fmax(-1.0, fmin(1.0, -C / rho)));
    const double roots[2] = {s - phi, M_PI - s - phi};
    double best = NAN;
    for (int i = 0; i < 2; i++) {
        const double x = remainder(roots[i], 2.0 * M_PI);
        if (-M_PI / 4.0 < x && x < M_PI / 4.0 && (isnan(best) || fabs(x - guess) < fabs(best - guess))) best = x;
    }
    return best;
}

/* Algorithm 2, the paper's backward sweep: every angle, from the distal joint to the base, as the root of its
 * Eq. (16) in (-pi/2, pi/2) nearest guess. T (nc) the tensions, fac (nj) each joint's cable-friction factor
 * (a cable carries T_j fac_k across joint k; NULL: 1), G (nj + 1, 3) [N] each link's weight in its own frame,
 * F (3) [N] the force on the tip point and M (3) [N m] the moment on the distal link (NULL: none), both in the
 * distal link's frame. Returns 0, or the joint (1-based) whose Eq. (16) has no root there (theta then holds the
 * joints beyond it). */
idx backward_sweep(const Robot *r, const double *T, const double *fac, const double *G, const double *F,
                   const double *M, const double *guess, double *theta) {
    const idx nj = r->nj, nc = r->nc;
    const double L = r->L, R = r->R;
    double f[3], m[3], t[3];
    for (int j = 0; j < 3; j++) f[j] = G[3 * nj + j] + F[j];
    const double arm[3] = {0.0, 0.0, r->tip_arm};
    cross3(arm, F, m);
    if (M) for (int j = 0; j < 3; j++) m[j] += M[j];
    for (idx k = nj - 1; k >= 0; k--) {
        const double *a = r->axes + 3 * k, *b = r->bends + 3 * k;
        double hT = 0.0, dT = 0.0;
        for (idx j = 0; j < nc; j++) {
            hT += T[j] * r->heights[k * nc + j];
            dT += T[j] * r->offsets[k * nc + j];
        }
        if (fac) { hT *= fac[k]; dT *= fac[k]; }
        const double Fb = dot3(b, f), Fz = f[2], Ma = dot3(a, m);
        const double x = half_angle_root(R * Fz - hT, dT + R * Fb, Ma + (L / 2.0 - R) * Fb, 0.5 * guess[k]);
        if (isnan(x)) return k + 1;
        theta[k] = 2.0 * x;
        /* carried into link k's frame: F <- Rot F, M <- Rot M + rel x (Rot F), rel = rho n (Eq. (19)) */
        const double sh = sin(x), ch = cos(x), st = 2.0 * sh * ch, omc = 2.0 * sh * sh;
        const double rho = (L - 2.0 * R) * ch + 2.0 * R;
        const double rel[3] = {rho * sh * b[0], rho * sh * b[1], rho * (sh * b[2] + ch)};
        double q[9];
        q[0] = 1.0 + omc * (a[0] * a[0] - 1.0); q[1] = st * -a[2] + omc * (a[0] * a[1]); q[2] = st * a[1] + omc * (a[0] * a[2]);
        q[3] = st * a[2] + omc * (a[1] * a[0]); q[4] = 1.0 + omc * (a[1] * a[1] - 1.0); q[5] = st * -a[0] + omc * (a[1] * a[2]);
        q[6] = st * -a[1] + omc * (a[2] * a[0]); q[7] = st * a[0] + omc * (a[2] * a[1]); q[8] = 1.0 + omc * (a[2] * a[2] - 1.0);
        double rf[3], rm[3];
        for (int i = 0; i < 3; i++) {
            rf[i] = q[3 * i] * f[0] + q[3 * i + 1] * f[1] + q[3 * i + 2] * f[2];
            rm[i] = q[3 * i] * m[0] + q[3 * i + 1] * m[1] + q[3 * i + 2] * m[2];
        }
        cross3(rel, rf, t);
        for (int i = 0; i < 3; i++) { m[i] = rm[i] + t[i]; f[i] = rf[i] + G[3 * k + i]; }
    }
    return 0;
}

/* The paper's first gravity update from theta (its shape without gravity, Algorithm 4 lines 2-4): each link's
 * weight and the tip's load where theta puts them, in their own frames (Algorithm 1), then Algorithm 2 from
 * there. theta is replaced where every joint has its root and stays within bound. scratch: 4 nj + 9 doubles;
 * b: a block for the chain. */
void gravity_start(const Robot *r, const Loads *l, double bound, double *theta, Block *b, double *scratch) {
    const idx nj = r->nj, n = nj + 1;
    chain_one(r, theta, b);
    double *G = scratch, *F = scratch + 3 * n, *M = F + 3, *th = M + 3, *fac = NULL;
    for (idx i = 0; i < n; i++) {                          /* G_i = m_i R_i^T g (Eq. (15)) */
        const double *Ri = b->rot + 9 * i;
        for (int j = 0; j < 3; j++)
            G[3 * i + j] = r->mass[i] * (Ri[j] * l->g[0] + Ri[3 + j] * l->g[1] + Ri[6 + j] * l->g[2]);
    }
    const double *Rn = b->rot + 9 * nj;
    double tip[3];
    for (int j = 0; j < 3; j++) tip[j] = r->m_tip * l->g[j] + (l->F ? l->F[j] : 0.0);
    for (int j = 0; j < 3; j++) {
        F[j] = Rn[j] * tip[0] + Rn[3 + j] * tip[1] + Rn[6 + j] * tip[2];
        M[j] = l->M ? Rn[j] * l->M[0] + Rn[3 + j] * l->M[1] + Rn[6 + j] * l->M[2] : 0.0;
    }
    if (l->mu != 0.0) {                                    /* the friction factors where theta puts them */
        fac = b->fac;
        double wrap = 0.0;
        for (idx k = 0; k < nj; k++) { fac[k] = exp(-l->mu * wrap); wrap += fabs(theta[k]); }
    }
    if (backward_sweep(r, l->T, fac, G, F, l->M ? M : NULL, theta, th) != 0) return;
    if (!(max_abs(nj, th) <= bound)) return;
    memcpy(theta, th, (size_t)nj * sizeof(double));
}

/* The chain of one sample: link orientations R_i (n, 3, 3), centres p_i (n, 3), rolling axes w_k, contact
 * points c_k and their rates e_k (nj, 3), half-angle sines s_k and cosines c_k, the tip.
 * The current link's orientation and centre are carried in locals (the outputs are only written): the same
 * operations in the same order as the matrix form in the comments, so the same bits, in about two thirds of the
 * instructions (the compiler cannot keep values in registers across stores through pointers that may alias);
 * not in less time, measured: the chain's latency, not its instruction count, bounds it. */
void chain_one(const Robot *r, const double *th, Block *b) {
    const idx nj = r->nj;
    const double *ax = r->axes, *bd = r->bends, L = r->L, R = r->R;
    double *Ri = b->rot, *pi = b->pos, *wi = b->w, *ci = b->con, *ei = b->e, *si = b->s, *cci = b->c;
    double r0 = 1.0, r1 = 0.0, r2 = 0.0, r3 = 0.0, r4 = 1.0, r5 = 0.0, r6 = 0.0, r7 = 0.0, r8 = 1.0;   /* Eq. (18) */
    double p0 = r->base[0], p1 = r->base[1], p2 = r->base[2];
    const double span = L - 2.0 * R, half = L / 2.0 - R;
    for (int j = 0; j < 9; j++) Ri[j] = (j % 4 == 0);
    pi[0] = p0; pi[1] = p1; pi[2] = p2;
    for (idx k = 0; k < nj; k++) {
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
    const double tip_arm = r->tip_arm;
    b->tip[0] = p0 + tip_arm * r2; b->tip[1] = p1 + tip_arm * r5; b->tip[2] = p2 + tip_arm * r8;   /* the tip */
}

/* Joint residuals tau_k = dV/dtheta_k (Eq. (16)) and their terms at th, for one sample (the block's hT and dT
 * are the sample's tension sums). */
void residual_one(const Robot *r, const Loads *l, const double *th, Block *t) {
    const idx nj = r->nj;
    chain_one(r, th, t);
    /* first moment of the distal masses, sum_{i>k} m_i p_i (+ the tip mass), and Q_k = first_k - m_k c_k */
    double acc[3] = {r->m_tip * t->tip[0], r->m_tip * t->tip[1], r->m_tip * t->tip[2]}, macc = r->m_tip;
    for (idx k = nj - 1; k >= 0; k--) {
        double mk = r->mass[k + 1];
        for (int j = 0; j < 3; j++) acc[j] += mk * t->pos[3 * (k + 1) + j];
        macc += mk;
        for (int j = 0; j < 3; j++) {
            t->first[3 * k + j] = acc[j];
            t->Q[3 * k + j] = acc[j] - macc * t->con[3 * k + j];
        }
    }
    double wrap = 0.0;
    const int friction = l->mu != 0.0;
    for (idx k = 0; k < nj; k++) {
        double sl = t->s[k] * t->hT[k] - t->c[k] * t->dT[k];                 /* Eqs. (1)-(4) */
        t->slope[k] = sl;
        double res = sl;
        if (friction) {
            double f = exp(-l->mu * wrap);
            t->fac[k] = f;
            res = sl * f;
            wrap += fabs(th[k]);
        }
        double *gwk = t->gw + 3 * k;
        cross3(l->g, t->w + 3 * k, gwk);                                      /* g x w_k */
        res -= dot3(t->Q + 3 * k, gwk);                                       /* Eq. (16) */
        if (l->F) {
            double *ak = t->arm + 3 * k, *fk = t->fw + 3 * k;
            for (int j = 0; j < 3; j++) ak[j] = t->tip[j] - t->con[3 * k + j];
            cross3(l->F, t->w + 3 * k, fk);                                   /* F x w_k */
            res -= dot3(ak, fk);
        }
        if (l->M) res -= dot3(t->w + 3 * k, l->M);
        t->tau[k] = res;
    }
}

/* d tau / d theta (nj, nj) of one sample from its residual's terms at th. */
void jacobian_one(const Robot *r, const Loads *l, const double *th, const Block *t, double *H) {
    const idx nj = r->nj;
    const double *restrict w = t->w, *restrict g = l->g, *restrict F = l->F;
    double *restrict Hr = H;                            /* (the terms' arrays and H never overlap) */
    const double g0 = g[0], g1 = g[1], g2 = g[2];
    for (idx li = 0; li < nj; li++) {
        const double wl0 = w[3 * li], wl1 = w[3 * li + 1], wl2 = w[3 * li + 2];
        const double Ql0 = t->Q[3 * li], Ql1 = t->Q[3 * li + 1], Ql2 = t->Q[3 * li + 2];
        const double wg = wl0 * g0 + wl1 * g1 + wl2 * g2, Qg = Ql0 * g0 + Ql1 * g1 + Ql2 * g2;
        if (F) {
            const double *al = t->arm + 3 * li;
            const double al0 = al[0], al1 = al[1], al2 = al[2];
            const double wF = dot3(w + 3 * li, F), aF = dot3(al, F);
            for (idx k = 0; k <= li; k++) {     /* H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g), l >= k */
                const double *wk = w + 3 * k;
                const double ww = wk[0] * wl0 + wk[1] * wl1 + wk[2] * wl2;
                double h = -(wk[0] * Ql0 + wk[1] * Ql1 + wk[2] * Ql2) * wg + ww * Qg;
                h += -(wk[0] * al0 + wk[1] * al1 + wk[2] * al2) * wF + ww * aF;   /* the tip force: a unit mass at the tip */
                Hr[k * nj + li] = h;
                Hr[li * nj + k] = h;
            }
        } else {
            for (idx k = 0; k <= li; k++) {
                const double *wk = w + 3 * k;
                const double ww = wk[0] * wl0 + wk[1] * wl1 + wk[2] * wl2;
                const double h = -(wk[0] * Ql0 + wk[1] * Ql1 + wk[2] * Ql2) * wg + ww * Qg;
                Hr[k * nj + li] = h;
                Hr[li * nj + k] = h;
            }
        }
    }
    if (l->M) {                                         /* d w_k/d theta_l = w_l x w_k (l < k): -w_k . (M x w_l) */
        for (idx li = 0; li < nj; li++) {
            double mw[3];
            cross3(l->M, t->w + 3 * li, mw);
            for (idx k = li + 1; k < nj; k++) H[k * nj + li] -= dot3(t->w + 3 * k, mw);
        }
    }
    const int friction = l->mu != 0.0;
    for (idx k = 0; k < nj; k++) {
        double curv = 0.5 * (t->s[k] * t->dT[k] + t->c[k] * t->hT[k]);      /* sum_j T_j d^2 l_jk / dtheta_k^2 */
        if (friction) {
            curv *= t->fac[k];
            double st = t->slope[k] * t->fac[k];
            for (idx m = 0; m < k; m++) {                /* d a_k/d theta_m = -mu sign(theta_m) a_k, m < k */
                double sg = (th[m] > 0.0) - (th[m] < 0.0);
                H[k * nj + m] += st * (-l->mu * sg);
            }
        }
        double d = r->distal_mass[k] * dot3(t->e + 3 * k, t->gw + 3 * k) + curv;
        if (l->F) d += dot3(t->e + 3 * k, t->fw + 3 * k);
        H[k * nj + k] += d;
    }
}

/* V (J) at the block's chain: sum over the gaps of the cables' lengths there times their tensions, less the
 * gravity and the tip force's work: sum_k [2 R T_k - 2 (s_k dT_k + c_k hT_k)] - sum_i m_i g.p_i - m_tip g.p_tip
 * - F.p_tip, T_k the tensions of the cables crossing joint k (l_jk = 2 (R - d_jk s_k - h_jk c_k), Eqs. (1)-(4)).
 * Conservative loads only (no cable friction, no tip moment). */
double potential_one(const Robot *r, const Loads *l, const Block *b) {
    const idx nj = r->nj, nc = r->nc;
    double cable = 0.0;
    for (idx k = 0; k < nj; k++) {
        double crossing = 0.0;
        for (idx j = 0; j < nc; j++) if (r->crossed[j] > k) crossing += l->T[j];
        cable += 2.0 * (r->R * crossing - b->s[k] * b->dT[k] - b->c[k] * b->hT[k]);
    }
    double grav = 0.0;
    for (idx i = 0; i <= nj; i++) grav -= r->mass[i] * dot3(b->pos + 3 * i, l->g);
    grav -= r->m_tip * dot3(b->tip, l->g);
    return cable + grav - (l->F ? dot3(b->tip, l->F) : 0.0);
}

/* The unit quaternion (x, y, z, w), w >= 0, of one rotation matrix m (3, 3), by Shepperd's method. */
void quaternion_of(const double *m, double *q) {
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

/* The backbone (base origin, link centres, tip) and its orientations (identity, the links', the tip's = the
 * last link's) from the block's chain. */
void shape_one(const Robot *r, Block *b) {
    const idx n = r->nj + 1;
    double *bb = b->backbone, *pq = b->path;
    for (int j = 0; j < 3; j++) bb[j] = 0.0;
    memcpy(bb + 3, b->pos, (size_t)(3 * n) * sizeof(double));
    memcpy(bb + 3 * (n + 1), b->tip, 3 * sizeof(double));
    pq[0] = pq[1] = pq[2] = 0.0; pq[3] = 1.0;
    for (idx k = 0; k < n; k++) quaternion_of(b->rot + 9 * k, pq + 4 * (k + 1));
    memcpy(pq + 4 * (n + 1), pq + 4 * n, 4 * sizeof(double));
}

/* d(tip position, tip rotation) / d theta (6, nj) from the block's chain: joint k turns everything distal about
 * w_k through c_k, so the tip moves by w_k x (p_tip - c_k) and turns by w_k. */
void tip_jacobian_one(const Robot *r, const Block *b, double *J) {
    const idx nj = r->nj;
    for (idx k = 0; k < nj; k++) {
        const double *w = b->w + 3 * k, *c = b->con + 3 * k;
        double arm[3] = {b->tip[0] - c[0], b->tip[1] - c[1], b->tip[2] - c[2]}, lin[3];
        cross3(w, arm, lin);
        for (int row = 0; row < 3; row++) { J[row * nj + k] = lin[row]; J[(row + 3) * nj + k] = w[row]; }
    }
}

/* d tau / d T (nj, nc) [m] from the block's half angles: dl_jk / dtheta_k = s_k h_kj - c_k d_kj (Eqs. (1)-(4)),
 * times the friction factor a_k with cable friction. */
void tension_jacobian_one(const Robot *r, const Block *b, int friction, double *D) {
    const idx nj = r->nj, nc = r->nc;
    for (idx k = 0; k < nj; k++) {
        const double f = friction ? b->fac[k] : 1.0;
        for (idx j = 0; j < nc; j++)
            D[k * nc + j] = (b->s[k] * r->heights[k * nc + j] - b->c[k] * r->offsets[k * nc + j]) * f;
    }
}
