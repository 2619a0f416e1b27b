/* Newton's method on one sample, compiled: the one implementation of the solver of solvers/newton.py (which
 * documents it and is its thin wrapper), for one sample and for every row of a batch alike.
 *
 * The iteration: the Newton step p = -H^-1 tau (Cholesky where H is symmetric positive definite, else LU with
 * partial pivoting, H + 1e-12 max|H| I where H is exactly singular), shortened to keep every angle inside
 * +-limit and backtracked on phi = |tau|^2 / 2 (Armijo); after a full step the chord step -H^-1 tau_new with the
 * same factors tells whether the iterate is converged (within xtol); a step within final_step ends it too;
 * that last step is taken and the residual and H evaluated where it ends. Where the line search on phi finds
 * no descent (a local minimum of phi that is no root) and the loads have a potential, the step
 * -(H + lambda I)^-1 tau, lambda lifting H's least eigenvalue to 1e-3 max|H|, is backtracked on the potential
 * V instead, which descends toward a stable equilibrium. A sample that ends without an equilibrium, or on an
 * unstable one (with stable_search), is solved again from its start taking that step on V wherever H is not
 * positive definite; the second answer replaces the first where it converged, unless the first converged and
 * the second is unstable too. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"

struct Work {
    idx nj, size;
    Layout lay;
    double *cur, *trial, *keep;   /* blocks: the iterate's terms, the candidate's, the first answer's */
    double *H, *fac, *p, *cand, *nxt, *last, *inv, *col, *start, *first_theta, *eig, *sweep;
    idx *piv;
    double *mem;
};

Work *work_new(idx nj) {
    Work *w = calloc(1, sizeof(Work));
    if (!w) return NULL;
    const idx size = block_size(nj);
    const idx total = 3 * size + 2 * nj * nj + 9 * nj + 2 * nj * nj + 2 * nj + 4 * nj + 9;
    w->mem = malloc((size_t)total * sizeof(double));
    w->piv = malloc((size_t)(nj > 0 ? nj : 1) * sizeof(idx));
    if (!w->mem || !w->piv) { free(w->mem); free(w->piv); free(w); return NULL; }
    double *q = w->mem;
    w->nj = nj; w->size = size; w->lay = layout_of(nj);
    w->cur = q; q += size; w->trial = q; q += size; w->keep = q; q += size;
    w->H = q; q += nj * nj; w->fac = q; q += nj * nj;
    w->p = q; q += nj; w->cand = q; q += nj; w->nxt = q; q += nj; w->last = q; q += nj; w->inv = q; q += nj;
    w->col = q; q += nj; w->start = q; q += nj; w->first_theta = q; q += nj; q += nj;
    w->eig = q; q += 2 * nj * nj + 2 * nj;              /* 2 nj^2 + 2 nj: the stability test's and lambda's */
    w->sweep = q;                                       /* 4 nj + 9: the gravity start's */
    return w;
}

void work_free(Work *w) {
    if (!w) return;
    free(w->mem); free(w->piv); free(w);
}

typedef struct { int status; long iterations; int positive; double last_step, residual; } Run;

static void swap_blocks(double **a, double **b) { double *t = *a; *a = *b; *b = t; }

/* The largest step length alpha <= 1 along p keeping every angle within 0.95 of its room to +-limit. */
static double room_alpha(idx nj, const double *theta, const double *p, double step, double limit) {
    if (step <= 0.95 * (limit - max_abs(nj, theta))) return 1.0;
    double room = INFINITY;
    for (idx k = 0; k < nj; k++) {
        double r = (p[k] > 0 ? limit - theta[k] : limit + theta[k]) / fmax(fabs(p[k]), 1e-300);
        if (r < room) room = r;
    }
    return fmin(1.0, 0.95 * room);
}

/* One run of the iteration from theta (overwritten with the end); the terms there in w->cur (its H in w->H
 * where converged). stable_steps: the step on V wherever H is not positive definite. */
static Run iterate(const Robot *r, const Loads *l, double *theta, const Options *o, int stable_steps, Work *w) {
    const idx nj = r->nj;
    const int conservative = l->mu == 0.0 && l->M == NULL;
    Run run = {S_NOT_CONVERGED, 0, 0, 0.0, NAN};
    Block cur = block_at(w->cur, &w->lay), trial = block_at(w->trial, &w->lay);
    double *H = w->H, *Fac = w->fac, *p = w->p, *cand = w->cand, *nxt = w->nxt, *last = w->last, *inv = w->inv,
           *col = w->col;
    idx *piv = w->piv;
    int chol = 0;
    residual_one(r, l, theta, &cur);
    for (long it = 1; it <= o->max_iterations; it++) {
        run.iterations = it;
        jacobian_one(r, l, theta, &cur, H);
        chol = conservative && cholesky(nj, H, Fac, col, inv) == 0;
        int factored = chol || lu(nj, H, Fac, piv) == 0;
        if (!factored) {                                 /* exactly singular: a nudge off the singularity */
            double eps = 1e-12 * (max_abs(nj * nj, H) + 1e-300);
            memcpy(w->eig, H, (size_t)(nj * nj) * sizeof(double));
            for (idx k = 0; k < nj; k++) w->eig[k * nj + k] += eps;
            factored = lu(nj, w->eig, Fac, piv) == 0;
        }
        if (factored) minus_solve(nj, chol ? inv : NULL, Fac, piv, cur.tau, p);
        else for (idx k = 0; k < nj; k++) p[k] = NAN;
        double step = max_abs(nj, p);
        if (step <= o->final_step) { memcpy(last, p, (size_t)nj * sizeof(double)); goto done; }
        int newton = isfinite(step);
        if (newton && stable_steps && conservative && !chol)
            newton = !is_unstable(nj, H, w->eig, piv);
        int accepted = 0;
        if (newton) {
            double alpha = room_alpha(nj, theta, p, step, o->limit), phi0 = half_square(nj, cur.tau);
            long attempt;
            for (attempt = 0; attempt < o->max_backtracks; attempt++) {
                for (idx k = 0; k < nj; k++) cand[k] = theta[k] + alpha * p[k];
                residual_one(r, l, cand, &trial);
                double phi = half_square(nj, trial.tau);
                if (isfinite(phi) && phi <= (1.0 - 1e-4 * alpha) * phi0) break;
                alpha *= 0.5;
            }
            if (attempt < o->max_backtracks) {
                accepted = 1;
                memcpy(theta, cand, (size_t)nj * sizeof(double));
                swap_blocks(&w->cur, &w->trial);
                { Block t = cur; cur = trial; trial = t; }
                if (attempt == 0 && alpha == 1.0 && factored) {   /* the chord step after a full step */
                    minus_solve(nj, chol ? inv : NULL, Fac, piv, cur.tau, nxt);
                    if (max_abs(nj, nxt) <= o->xtol) { memcpy(last, nxt, (size_t)nj * sizeof(double)); goto done; }
                }
            }
        }
        if (!accepted && conservative) {                 /* descend V with a convexified H */
            double lam = symmetric_min_eigenvalue(nj, H, w->eig);
            double shift = fmax(0.0, 1e-3 * (max_abs(nj * nj, H) + 1e-300) - lam);
            memcpy(w->eig, H, (size_t)(nj * nj) * sizeof(double));
            for (idx k = 0; k < nj; k++) w->eig[k * nj + k] += shift;
            int spd = cholesky(nj, w->eig, Fac, col, inv) == 0;
            if (spd || lu(nj, w->eig, Fac, piv) == 0) {
                minus_solve(nj, spd ? inv : NULL, Fac, piv, cur.tau, p);
                double pstep = max_abs(nj, p);
                if (isfinite(pstep)) {
                    double alpha = room_alpha(nj, theta, p, pstep, o->limit);
                    double V0 = potential_one(r, l, &cur), slope = 0.0;
                    for (idx k = 0; k < nj; k++) slope += cur.tau[k] * p[k];     /* dV/dalpha at 0 */
                    for (long attempt = 0; attempt < o->max_backtracks; attempt++) {
                        for (idx k = 0; k < nj; k++) cand[k] = theta[k] + alpha * p[k];
                        residual_one(r, l, cand, &trial);
                        double V = potential_one(r, l, &trial);
                        if (isfinite(half_square(nj, trial.tau)) && V <= V0 + 1e-4 * alpha * slope) {
                            accepted = 1;
                            memcpy(theta, cand, (size_t)nj * sizeof(double));
                            swap_blocks(&w->cur, &w->trial);
                            { Block t = cur; cur = trial; trial = t; }
                            break;
                        }
                        alpha *= 0.5;
                    }
                }
            }
        }
        run.last_step = step;
        run.residual = max_abs(nj, cur.tau);
        if (!accepted) { run.status = S_STUCK; return run; }
    }
    run.residual = max_abs(nj, cur.tau);
    return run;
done:                                                    /* take the last (tiny) step too: one more residual */
    for (idx k = 0; k < nj; k++) theta[k] += last[k];
    residual_one(r, l, theta, &trial);
    swap_blocks(&w->cur, &w->trial);
    { Block t = cur; cur = trial; trial = t; }
    run.last_step = max_abs(nj, last);
    run.residual = max_abs(nj, cur.tau);
    /* H at the answer itself, not at the iterate before the last steps: the stability test and the input
     * sensitivity (covariance, compliance) read it */
    jacobian_one(r, l, theta, &cur, H);
    run.positive = conservative && cholesky(nj, H, Fac, col, inv) == 0;
    run.status = max_abs(nj, theta) < o->limit ? S_CONVERGED : S_AT_LIMIT;
    return run;
}

/* The run's terms (and H, and the backbone's poses where converged) into a block; the fields this sample has
 * none of are zero (the friction factors without friction, the tip force's terms without one, the backbone's
 * poses where it did not converge), never what the working memory held before. */
static void keep_run(const Robot *r, const Loads *l, const Run *run, Work *w, double *block) {
    const idx nj = r->nj;
    memcpy(block, w->cur, (size_t)w->size * sizeof(double));
    Block b = block_at(block, &w->lay);
    memcpy(b.H, w->H, (size_t)(nj * nj) * sizeof(double));
    if (l->mu == 0.0) memset(b.fac, 0, (size_t)nj * sizeof(double));
    if (!l->F) {
        memset(b.arm, 0, (size_t)(3 * nj) * sizeof(double));
        memset(b.fw, 0, (size_t)(3 * nj) * sizeof(double));
    }
    if (run->status == S_CONVERGED) {
        shape_one(r, &b);
    } else {
        memset(b.backbone, 0, (size_t)(3 * (nj + 3)) * sizeof(double));
        memset(b.path, 0, (size_t)(4 * (nj + 3)) * sizeof(double));
    }
}

/* One sample: from theta (cold: from the shape without gravity, clipped to +-0.95 limit), the answer into theta,
 * its block (every field at the end: the terms, H, and where converged the backbone's poses) and its info row. */
void solve_one(const Robot *r, const Loads *l, double *theta, int cold, const Options *o, Work *w, double *block,
               Outcome *info) {
    const idx nj = r->nj;
    Block out = block_at(block, &w->lay), cur = block_at(w->cur, &w->lay), trial = block_at(w->trial, &w->lay);
    tension_sums(r, l->T, cur.hT, cur.dT);
    memcpy(trial.hT, cur.hT, (size_t)nj * sizeof(double));
    memcpy(trial.dT, cur.dT, (size_t)nj * sizeof(double));
    memset(info, 0, sizeof *info);
    info->residual = NAN;
    int pulled = 0;
    for (idx j = 0; j < r->nc; j++) if (l->T[j] > 0.0) pulled = 1;
    int gravity = r->massive && (l->g[0] != 0.0 || l->g[1] != 0.0 || l->g[2] != 0.0);
    int loaded = (l->F && (l->F[0] != 0.0 || l->F[1] != 0.0 || l->F[2] != 0.0)) ||
                 (l->M && (l->M[0] != 0.0 || l->M[1] != 0.0 || l->M[2] != 0.0));
    if (cold) {                       /* the shape without gravity, then the paper's first gravity update */
        cold_start(r, cur.hT, cur.dT, 0.95 * o->limit, theta);
        if (gravity || loaded) gravity_start(r, l, 0.95 * o->limit, theta, &trial, w->sweep);
    }
    if (!pulled && !gravity && !loaded) {             /* (nothing solved: the block zero but for the sums) */
        info->status = S_DEGENERATE;
        memset(block, 0, (size_t)w->size * sizeof(double));
        memcpy(out.hT, cur.hT, (size_t)nj * sizeof(double));
        memcpy(out.dT, cur.dT, (size_t)nj * sizeof(double));
        return;
    }
    if (!(max_abs(nj, theta) < o->limit)) {
        info->status = S_BAD_START;
        memset(block, 0, (size_t)w->size * sizeof(double));
        memcpy(out.hT, cur.hT, (size_t)nj * sizeof(double));
        memcpy(out.dT, cur.dT, (size_t)nj * sizeof(double));
        return;
    }
    const int conservative = l->mu == 0.0 && l->M == NULL;
    memcpy(w->start, theta, (size_t)nj * sizeof(double));
    Run first = iterate(r, l, theta, o, 0, w);
    int unstable = 0;
    if (first.status == S_CONVERGED && !first.positive) unstable = is_unstable(nj, w->H, w->eig, w->piv);
    keep_run(r, l, &first, w, block);
    Run chosen = first;
    long iterations = first.iterations;
    int retried = 0;
    if (conservative && (first.status != S_CONVERGED || (unstable && o->stable_search))) {
        memcpy(w->first_theta, theta, (size_t)nj * sizeof(double));
        memcpy(theta, w->start, (size_t)nj * sizeof(double));
        Run again = iterate(r, l, theta, o, 1, w);
        iterations += again.iterations;
        int again_unstable = 0;
        if (again.status == S_CONVERGED && !again.positive) again_unstable = is_unstable(nj, w->H, w->eig, w->piv);
        if (again.status == S_CONVERGED && !(first.status == S_CONVERGED && again_unstable)) {
            keep_run(r, l, &again, w, block);
            chosen = again;
            unstable = again_unstable;
            retried = 1;
        } else {
            memcpy(theta, w->first_theta, (size_t)nj * sizeof(double));
        }
    }
    info->status = chosen.status;
    info->iterations = iterations;
    info->last_step = chosen.last_step;
    info->residual = chosen.residual;
    info->converged = chosen.status == S_CONVERGED;
    info->unstable = chosen.status == S_CONVERGED && unstable;
    info->positive = (uint8_t)chosen.positive;
    info->retried = (uint8_t)retried;
}
