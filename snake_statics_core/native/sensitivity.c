/* The input sensitivity and the tip covariance of analysis/uncertainty.py (which documents them and is their
 * thin wrapper), per sample, from the sample's block (its terms and H at the equilibrium):
 * d tau/d u = [d tau/d T active | -(w_k x Q_k) A] (n_joints, n_cables + 3), D = -H^-1 d tau/d u; with sigma
 * (n_cables + 3)^2, J the tip Jacobian (6, n_joints) and cov = sym(J D sigma D^T J^T) (6, 6). */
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
    return nj * nj + nj * nu + 2 * nj + 6 * nj + 12 * nu + nj * nc;
}

/* 0, or -1 where H is singular. active (nc): d T_true / d T_measured per cable; A (3, 3): d g_base / d delta. */
int sensitivity_one(const Robot *r, const Layout *lay, const double *block, int friction, const double *active, const double *A,
                    const double *sigma, double *D, double *cov, double *work, idx *piv) {
    const idx nj = r->nj, nc = r->nc, nu = nc + 3;
    const Block b = block_at((double *)block, lay);
    double *LU = work, *M = LU + nj * nj, *rhs = M + nj * nu, *x = rhs + nj, *J = x + nj, *JD = J + 6 * nj,
           *JDS = JD + 6 * nu, *Dt = JDS + 6 * nu;
    tension_jacobian_one(r, &b, friction, Dt);
    for (idx k = 0; k < nj; k++) {                       /* d tau / d u (nj, nu) */
        for (idx j = 0; j < nc; j++) M[k * nu + j] = Dt[k * nc + j] * active[j];
        double gj[3];
        cross3(b.w + 3 * k, b.Q + 3 * k, gj);
        for (int m = 0; m < 3; m++) M[k * nu + nc + m] = -(gj[0] * A[m] + gj[1] * A[3 + m] + gj[2] * A[6 + m]);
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
