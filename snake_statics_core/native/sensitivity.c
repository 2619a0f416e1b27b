/* The input sensitivity and the tip covariance of analysis/uncertainty.py (which documents them and is their
 * thin wrapper), per sample, from the sample's block (its terms and H at the equilibrium):
 * d tau/d u = [d tau/d T active | -(w_k x Q_k) A] (n_joints, n_cables + 3), D = -H^-1 d tau/d u; with sigma
 * (n_cables + 3)^2, J the tip Jacobian (6, n_joints) and cov = sym(J D sigma D^T J^T) (6, 6).
 * Also the sensitivities the inverse statics reads (analysis/inverse.py): d theta/d T, d p/d T, the tip compliance
 * and its largest eigenvalue. */
#include <math.h>
#include <string.h>


#include "engine.h"

static inline void cross3(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

idx sensitivity_work_size(idx nj, idx nc) {
    const idx nu = nc + 3;
    return nj * nj + nj * nu + 2 * nj + 6 * nj + 12 * nu + nj * nc + nu * nu;
}

/* R(q) (3, 3) of a unit quaternion (x, y, z, w): the rotation it stands for. */
void rotation_of(const double *q, double *R) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    const double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, xw = x * w, yw = y * w,
                 zw = z * w;
    R[0] = 1 - 2 * (yy + zz); R[1] = 2 * (xy - zw); R[2] = 2 * (xz + yw);
    R[3] = 2 * (xy + zw); R[4] = 1 - 2 * (xx + zz); R[5] = 2 * (yz - xw);
    R[6] = 2 * (xz - yw); R[7] = 2 * (yz + xw); R[8] = 1 - 2 * (xx + yy);
}

/* 0, or -1 where H is singular. The inputs u: each cable's tension as measured (times its gain where it is not
 * floored, noise->active), then a small world-frame rotation delta of the reported base orientation: the true
 * one is Exp(delta) R(q_wb) Rot(v), so gravity in base_link moves by A delta with A = R_true^T [g_w]_x,
 * g_w = (0, 0, -|g|): column 0 of A is -|g| R_true[1, :], column 1 is |g| R_true[0, :], column 2 zero.
 * With noise->tension_variance, the covariance of u is diag(variances) and noise->orientation_covariance (or 0),
 * and cov the tip pose's, J D Sigma_u D^T J^T made symmetric. */
int sensitivity_one(const Robot *r, const Layout *lay, const double *block, int friction, const Noise *noise,
                    double *D, double *cov, double *work, idx *piv) {
    const idx nj = r->nj, nc = r->nc, nu = nc + 3;
    const Block b = block_at((double *)block, lay);
    double *LU = work, *M = LU + nj * nj, *rhs = M + nj * nu, *x = rhs + nj, *J = x + nj, *JD = J + 6 * nj,
           *JDS = JD + 6 * nu, *Dt = JDS + 6 * nu, *S = Dt + nj * nc;
    double R[9], Rt[9], A[9];
    rotation_of(noise->q, R);
    if (noise->tilt) {                                   /* R_true = R(q_wb) Rot(v) */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                Rt[3 * i + j] = R[3 * i] * noise->tilt[j] + R[3 * i + 1] * noise->tilt[3 + j] +
                                R[3 * i + 2] * noise->tilt[6 + j];
        memcpy(R, Rt, sizeof R);
    }
    const double *g = noise->g, gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    for (int i = 0; i < 3; i++) {                        /* A = R^T [(0, 0, -1)]_x |g| */
        A[3 * i] = -R[3 + i] * gn;
        A[3 * i + 1] = R[i] * gn;
        A[3 * i + 2] = 0.0 * gn;
    }
    tension_jacobian_one(r, &b, friction, Dt);
    for (idx k = 0; k < nj; k++) {                       /* d tau / d u (nj, nu) */
        for (idx j = 0; j < nc; j++) M[k * nu + j] = Dt[k * nc + j] * (noise->active ? noise->active[j] : 1.0);
        double gj[3];
        cross3(b.w + 3 * k, b.Q + 3 * k, gj);
        for (int m = 0; m < 3; m++) M[k * nu + nc + m] = -(gj[0] * A[m] + gj[1] * A[3 + m] + gj[2] * A[6 + m]);
    }
    const double *sigma = NULL;
    if (cov) {                                           /* Sigma_u (nu, nu) */
        for (idx i = 0; i < nu * nu; i++) S[i] = 0.0;
        for (idx j = 0; j < nc; j++) S[j * nu + j] = noise->tension_variance[j];
        if (noise->orientation_covariance)
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) S[(nc + i) * nu + nc + j] = noise->orientation_covariance[3 * i + j];
        sigma = S;
    }
    if (lu(nj, b.H, LU, piv) != 0) return -1;
    for (idx col = 0; col < nu; col++) {                 /* D = -H^-1 d tau/d u, a column at a time */
        for (idx k = 0; k < nj; k++) rhs[k] = M[k * nu + col];
        minus_solve(nj, NULL, LU, piv, rhs, x);
        for (idx k = 0; k < nj; k++) D[k * nu + col] = x[k];
    }
    if (!cov) return 0;
    tip_jacobian_one(r, &b, J);                          /* J (6, nj): w_k x (tip - c_k) and w_k */
    for (int row = 0; row < 6; row++)                    /* JD = J D (6, nu) */
        for (idx col = 0; col < nu; col++) {
            double acc = 0.0;
            for (idx k = 0; k < nj; k++) acc += J[row * nj + k] * D[k * nu + col];
            JD[row * nu + col] = acc;
        }
    for (int row = 0; row < 6; row++)                    /* JDS = JD sigma (6, nu) */
        for (idx col = 0; col < nu; col++) {
            double acc = 0.0;
            for (idx m = 0; m < nu; m++) acc += JD[row * nu + m] * sigma[m * nu + col];
            JDS[row * nu + col] = acc;
        }
    for (int row = 0; row < 6; row++)                    /* C = JDS JD^T, made symmetric */
        for (int q = 0; q < 6; q++) {
            double acc = 0.0;
            for (idx m = 0; m < nu; m++) acc += JDS[row * nu + m] * JD[q * nu + m];
            cov[row * 6 + q] = acc;
        }
    for (int row = 0; row < 6; row++)
        for (int q = 0; q < row; q++) cov[row * 6 + q] = cov[q * 6 + row] = 0.5 * (cov[row * 6 + q] + cov[q * 6 + row]);
    (void)friction;
    return 0;
}

/* ---- the inverse's sensitivities (analysis/inverse.py documents them and is their thin wrapper) ------------ */
idx tip_sensitivity_work_size(idx nj, idx nc) {
    return nj * nj + nj * nc + 6 * nj + 2 * nj + 3 * nj + 9 + 3 * 3 + 2 * 3;
}

/* At one sample's equilibrium (its block: the terms and H): S = d theta/d T = -H^-1 d tau/d T (nj, nc), A = d p/d T
 * = J_p S (3, nc), the tip compliance C = J_p H^-1 J_p^T (3, 3) (J_p the tip Jacobian's position rows), one LU of
 * H for both, and lam, the largest eigenvalue of C's symmetric part. 0, or -1 where H is singular. */
int tip_sensitivity_one(const Robot *r, const Layout *lay, const double *block, int friction, double *A, double *S,
                        double *C, double *lam, double *work, idx *piv) {
    const idx nj = r->nj, nc = r->nc;
    const Block b = block_at((double *)block, lay);
    double *LU = work, *Dt = LU + nj * nj, *J = Dt + nj * nc, *rhs = J + 6 * nj, *x = rhs + nj, *Y = x + nj,
           *sym = Y + 3 * nj, *eig = sym + 9;
    if (lu(nj, b.H, LU, piv) != 0) return -1;
    tension_jacobian_one(r, &b, friction, Dt);
    tip_jacobian_one(r, &b, J);
    for (idx j = 0; j < nc; j++) {                       /* S = -H^-1 d tau/d T, a column at a time */
        for (idx k = 0; k < nj; k++) rhs[k] = Dt[k * nc + j];
        minus_solve(nj, NULL, LU, piv, rhs, x);
        for (idx k = 0; k < nj; k++) S[k * nc + j] = x[k];
    }
    for (int q = 0; q < 3; q++) {                        /* Y = H^-1 J_p^T (nj, 3), stored by columns */
        minus_solve(nj, NULL, LU, piv, J + q * nj, x);
        for (idx k = 0; k < nj; k++) Y[q * nj + k] = -x[k];
    }
    for (int row = 0; row < 3; row++) {
        const double *Jr = J + row * nj;
        for (idx j = 0; j < nc; j++) {                   /* A = J_p S */
            double acc = 0.0;
            for (idx k = 0; k < nj; k++) acc += Jr[k] * S[k * nc + j];
            A[row * nc + j] = acc;
        }
        for (int q = 0; q < 3; q++) {                    /* C = J_p Y */
            double acc = 0.0;
            for (idx k = 0; k < nj; k++) acc += Jr[k] * Y[q * nj + k];
            C[row * 3 + q] = acc;
        }
    }
    for (int i = 0; i < 3; i++)                          /* the largest eigenvalue of sym(C): minus the least of -sym(C) */
        for (int j = 0; j < 3; j++) sym[3 * i + j] = -0.5 * (C[3 * i + j] + C[3 * j + i]);
    *lam = -symmetric_min_eigenvalue(3, sym, eig);
    return 0;
}
