/* Small dense linear algebra of the engine (row-major n x n): Cholesky and LU factors and their solves, the
 * least eigenvalue of a symmetric matrix, the eigenvalues' real parts of a general one, and the stability test
 * built on them. n is a robot's n_joints (12-link robot: 11). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"

/* Cholesky factor L (lower, row-major) of a symmetric positive definite A, and inv, the reciprocals of its
 * diagonal (col: n doubles of scratch); 0 on success, -1 if A is not. */
int cholesky(idx n, const double *restrict A, double *restrict L, double *restrict col, double *restrict inv) {
    /* column by column ("right-looking"): once column j is known, every entry below and right of it is
     * updated independently of the others (the processor overlaps them), where the row-by-row form waits on
     * each entry in turn; each entry takes the same subtractions in the same order, so the same bits */
    for (idx i = 0; i < n; i++)
        for (idx j = 0; j <= i; j++) L[i * n + j] = A[i * n + j];
    for (idx j = 0; j < n; j++) {
        const double s = L[j * n + j];
        if (!(s > 0.0)) return -1;
        const double d = sqrt(s), r = 1.0 / d;          /* one division a column, then products */
        L[j * n + j] = d;
        inv[j] = r;
        for (idx i = j + 1; i < n; i++) col[i] = L[i * n + j] *= r;   /* (a copy in order: */
        for (idx i = j + 1; i < n; i++) {
            const double lij = col[i];
            double *Li = L + i * n;
            for (idx k = j + 1; k <= i; k++) Li[k] -= lij * col[k];   /* read so, 0.96 of the time) */
        }
    }
    return 0;
}

/* LU factors (in place of a copy of A, row-major) with partial pivoting; 0, or -1 for an exact zero pivot. */
int lu(idx n, const double *A, double *LU, idx *piv) {
    memcpy(LU, A, (size_t)(n * n) * sizeof(double));
    for (idx k = 0; k < n; k++) {
        idx p = k;
        for (idx i = k + 1; i < n; i++) if (fabs(LU[i * n + k]) > fabs(LU[p * n + k])) p = i;
        piv[k] = p;
        if (LU[p * n + k] == 0.0) return -1;
        if (p != k)
            for (idx j = 0; j < n; j++) { double x = LU[k * n + j]; LU[k * n + j] = LU[p * n + j]; LU[p * n + j] = x; }
        for (idx i = k + 1; i < n; i++) {
            double f = LU[i * n + k] /= LU[k * n + k];
            for (idx j = k + 1; j < n; j++) LU[i * n + j] -= f * LU[k * n + j];
        }
    }
    return 0;
}

/* x = -A^-1 b from the factors (inv given: L L^T, inv the reciprocals of L's diagonal; else LU with pivots). */
void minus_solve(idx n, const double *restrict inv, const double *restrict F, const idx *restrict piv,
                 const double *restrict b, double *restrict x) {
    for (idx i = 0; i < n; i++) x[i] = -b[i];
    if (inv) {
        for (idx k = 0; k < n; k++) {                   /* L y = -b, column by column (as the factor) */
            const double xk = x[k] * inv[k];
            x[k] = xk;
            for (idx i = k + 1; i < n; i++) x[i] -= F[i * n + k] * xk;
        }
        for (idx i = n - 1; i >= 0; i--) {              /* L^T x = y, column by column */
            const double *Fi = F + i * n;
            const double xi = x[i] * inv[i];
            x[i] = xi;
            for (idx k = 0; k < i; k++) x[k] -= Fi[k] * xi;
        }
        return;
    }
    for (idx k = 0; k < n; k++)
        if (piv[k] != k) { double t = x[k]; x[k] = x[piv[k]]; x[piv[k]] = t; }
    for (idx i = 0; i < n; i++) {
        const double *Fi = F + i * n;
        double xi = x[i];
        for (idx k = 0; k < i; k++) xi -= Fi[k] * x[k];
        x[i] = xi;
    }
    for (idx i = n - 1; i >= 0; i--) {
        const double *Fi = F + i * n;
        double xi = x[i];
        for (idx k = i + 1; k < n; k++) xi -= Fi[k] * x[k];
        x[i] = xi / Fi[i];
    }
}

double max_abs(idx n, const double *x) {
    double m = 0.0;
    for (idx i = 0; i < n; i++) {
        double a = fabs(x[i]);
        if (!(a <= m)) m = a;                            /* NaN propagates */
    }
    return m;
}

double half_square(idx n, const double *x) {
    double s = 0.0;
    for (idx i = 0; i < n; i++) s += x[i] * x[i];
    return 0.5 * s;
}

/* The least eigenvalue of a symmetric S (n x n): Householder reduction to a tridiagonal matrix (work: n^2 + 2n
 * doubles), then bisection on the Sturm count to the last bits. */
double symmetric_min_eigenvalue(idx n, const double *S, double *work) {
    double *A = work, *d = A + n * n, *e = d + n;
    memcpy(A, S, (size_t)(n * n) * sizeof(double));
    for (idx k = 0; k + 2 < n; k++) {                   /* zero column k below the subdiagonal */
        double norm = 0.0;
        for (idx i = k + 1; i < n; i++) norm += A[i * n + k] * A[i * n + k];
        norm = sqrt(norm);
        double x0 = A[(k + 1) * n + k];
        if (norm == 0.0) { e[k] = 0.0; continue; }
        double alpha = x0 > 0.0 ? -norm : norm;
        /* v = x - alpha e_1, stored in column k below the diagonal; beta = 2 / v.v */
        A[(k + 1) * n + k] = x0 - alpha;
        double vv = 0.0;
        for (idx i = k + 1; i < n; i++) vv += A[i * n + k] * A[i * n + k];
        e[k] = alpha;
        if (vv == 0.0) continue;
        double beta = 2.0 / vv, vp = 0.0;
        double *p = d;                                   /* (d is free until the end: p lives there) */
        for (idx i = k + 1; i < n; i++) {                /* p = beta A v */
            double acc = 0.0;
            for (idx j = k + 1; j < n; j++) acc += A[i * n + j] * A[j * n + k];
            p[i] = beta * acc;
            vp += A[i * n + k] * p[i];
        }
        double K = 0.5 * beta * vp;
        for (idx i = k + 1; i < n; i++) p[i] -= K * A[i * n + k];          /* q = p - K v */
        for (idx i = k + 1; i < n; i++)                  /* A -= v q^T + q v^T */
            for (idx j = k + 1; j < n; j++) A[i * n + j] -= A[i * n + k] * p[j] + p[i] * A[j * n + k];
    }
    for (idx i = 0; i < n; i++) d[i] = A[i * n + i];
    if (n > 1) e[n - 2] = A[(n - 1) * n + (n - 2)];
    double lo = INFINITY, hi = -INFINITY;                /* Gershgorin bounds */
    for (idx i = 0; i < n; i++) {
        double rad = (i > 0 ? fabs(e[i - 1]) : 0.0) + (i + 1 < n ? fabs(e[i]) : 0.0);
        lo = fmin(lo, d[i] - rad);
        hi = fmax(hi, d[i] + rad);
    }
    if (!isfinite(lo) || !isfinite(hi)) return NAN;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;              /* the interval is one ulp wide */
        idx below = 0;                                   /* eigenvalues < mid (Sturm sequence) */
        double q = d[0] - mid;
        if (q < 0.0) below++;
        for (idx i = 1; i < n; i++) {
            double den = q != 0.0 ? q : 1e-300 * (fabs(e[i - 1]) + 1e-300);
            q = d[i] - mid - e[i - 1] * e[i - 1] / den;
            if (q < 0.0) below++;
        }
        if (below >= 1) hi = mid; else lo = mid;
    }
    return 0.5 * (lo + hi);
}

/* The eigenvalues' least real part of a general A (n x n): reduction to Hessenberg form by elimination with
 * pivoting, then the shifted QR iteration (Francis double shift), as in Wilkinson and Reinsch's hqr.
 * work: n^2 doubles. Returns -1 where the iteration does not converge. */
static int least_real_part(idx n, const double *H, double *work, double *out) {
    double *a0 = work;
    memcpy(a0, H, (size_t)(n * n) * sizeof(double));
#define A(i, j) a0[((i) - 1) * n + ((j) - 1)]
    for (idx m = 2; m < n; m++) {                        /* elimination to Hessenberg form (1-based) */
        double x = 0.0;
        idx i = m;
        for (idx j = m; j <= n; j++)
            if (fabs(A(j, m - 1)) > fabs(x)) { x = A(j, m - 1); i = j; }
        if (i != m) {
            for (idx j = m - 1; j <= n; j++) { double t = A(i, j); A(i, j) = A(m, j); A(m, j) = t; }
            for (idx j = 1; j <= n; j++) { double t = A(j, i); A(j, i) = A(j, m); A(j, m) = t; }
        }
        if (x != 0.0) {
            for (i = m + 1; i <= n; i++) {
                double y = A(i, m - 1);
                if (y != 0.0) {
                    y /= x;
                    A(i, m - 1) = y;
                    for (idx j = m; j <= n; j++) A(i, j) -= y * A(m, j);
                    for (idx j = 1; j <= n; j++) A(j, m) += y * A(j, i);
                }
            }
        }
    }
    for (idx i = 3; i <= n; i++)                         /* the multipliers are not part of the Hessenberg matrix */
        for (idx j = 1; j <= i - 2; j++) A(i, j) = 0.0;
    double least = INFINITY, anorm = 0.0, t = 0.0;
    for (idx i = 1; i <= n; i++)
        for (idx j = (i > 1 ? i - 1 : 1); j <= n; j++) anorm += fabs(A(i, j));
    idx nn = n, l = 1;
    while (nn >= 1) {
        int its = 0;
        do {
            for (l = nn; l >= 2; l--) {                  /* a small subdiagonal element splits the matrix */
                double s = fabs(A(l - 1, l - 1)) + fabs(A(l, l));
                if (s == 0.0) s = anorm;
                if (fabs(A(l, l - 1)) + s == s) { A(l, l - 1) = 0.0; break; }
            }
            double x = A(nn, nn);
            if (l == nn) {                               /* one root */
                least = fmin(least, x + t);
                nn--;
            } else {
                double y = A(nn - 1, nn - 1), w = A(nn, nn - 1) * A(nn - 1, nn);
                if (l == nn - 1) {                       /* two roots */
                    double p = 0.5 * (y - x), q = p * p + w, z = sqrt(fabs(q));
                    x += t;
                    if (q >= 0.0) {                      /* real */
                        z = p + (p >= 0.0 ? z : -z);
                        least = fmin(least, x + z);
                        least = fmin(least, z != 0.0 ? x - w / z : x + z);
                    } else {
                        least = fmin(least, x + p);      /* a complex pair: real part x + p */
                    }
                    nn -= 2;
                } else {
                    if (its == 60) return -1;
                    if (its == 10 || its == 20 || its == 40) {   /* an exceptional shift */
                        t += x;
                        for (idx i = 1; i <= nn; i++) A(i, i) -= x;
                        double s = fabs(A(nn, nn - 1)) + fabs(A(nn - 1, nn - 2));
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }
                    ++its;
                    idx m;
                    double p = 0.0, q = 0.0, r = 0.0, z;
                    for (m = nn - 2; m >= l; m--) {      /* two small consecutive subdiagonal elements */
                        z = A(m, m);
                        r = x - z;
                        double s = y - z;
                        p = (r * s - w) / A(m + 1, m) + A(m, m + 1);
                        q = A(m + 1, m + 1) - z - r - s;
                        r = A(m + 2, m + 1);
                        s = fabs(p) + fabs(q) + fabs(r);
                        p /= s; q /= s; r /= s;
                        if (m == l) break;
                        double u = fabs(A(m, m - 1)) * (fabs(q) + fabs(r));
                        double v = fabs(p) * (fabs(A(m - 1, m - 1)) + fabs(z) + fabs(A(m + 1, m + 1)));
                        if (u + v == v) break;
                    }
                    for (idx i = m + 2; i <= nn; i++) {
                        A(i, i - 2) = 0.0;
                        if (i != m + 2) A(i, i - 3) = 0.0;
                    }
                    for (idx k = m; k <= nn - 1; k++) {  /* the double QR step on rows l..nn, columns m..nn */
                        if (k != m) {
                            p = A(k, k - 1);
                            q = A(k + 1, k - 1);
                            r = k != nn - 1 ? A(k + 2, k - 1) : 0.0;
                            x = fabs(p) + fabs(q) + fabs(r);
                            if (x != 0.0) { p /= x; q /= x; r /= x; }
                        }
                        double s = sqrt(p * p + q * q + r * r);
                        if (p < 0.0) s = -s;
                        if (s != 0.0) {
                            if (k == m) {
                                if (l != m) A(k, k - 1) = -A(k, k - 1);
                            } else {
                                A(k, k - 1) = -s * x;
                            }
                            p += s;
                            x = p / s; y = q / s; z = r / s;
                            q /= p; r /= p;
                            for (idx j = k; j <= nn; j++) {
                                p = A(k, j) + q * A(k + 1, j);
                                if (k != nn - 1) { p += r * A(k + 2, j); A(k + 2, j) -= p * z; }
                                A(k + 1, j) -= p * y;
                                A(k, j) -= p * x;
                            }
                            idx mmin = nn < k + 3 ? nn : k + 3;
                            for (idx i = l; i <= mmin; i++) {
                                p = x * A(i, k) + y * A(i, k + 1);
                                if (k != nn - 1) { p += z * A(i, k + 2); A(i, k + 2) -= p * r; }
                                A(i, k + 1) -= p * q;
                                A(i, k) -= p;
                            }
                        }
                    }
                }
            }
        } while (l < nn - 1);
    }
#undef A
    *out = least;
    return 0;
}

/* The stability test of an equilibrium with Jacobian H = d tau / d theta (n x n): unstable when an eigenvalue
 * (its real part, where H is not symmetric: cable friction, a tip moment) is below -1e-9 max |H|. H symmetric
 * within 1e-14 max |H| is tested on its symmetric part: stable at once where a Cholesky factor exists, else by
 * its least eigenvalue. 1 unstable, 0 stable; where the QR iteration of a general H does not converge the
 * equilibrium is not called stable (1). work: 2 n^2 + 2n doubles. */
int is_unstable(idx n, const double *H, double *work, idx *iwork) {
    (void)iwork;
    double scale = max_abs(n * n, H) + 1e-300, asym = 0.0;
    for (idx i = 0; i < n; i++)
        for (idx j = 0; j < i; j++) asym = fmax(asym, fabs(H[i * n + j] - H[j * n + i]));
    if (!isfinite(scale)) return 1;
    double *S = work, *rest = work + n * n;
    if (asym <= 1e-14 * scale) {
        for (idx i = 0; i < n; i++)
            for (idx j = 0; j < n; j++) S[i * n + j] = 0.5 * (H[i * n + j] + H[j * n + i]);
        if (cholesky(n, S, rest, rest + n * n, rest + n * n + n) == 0) return 0;
        double lam = symmetric_min_eigenvalue(n, S, rest);
        return lam < -1e-9 * (max_abs(n * n, S) + 1e-300);
    }
    double least;
    if (least_real_part(n, H, S, &least) != 0) return 1;
    return least < -1e-9 * scale;
}
