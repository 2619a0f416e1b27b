/* The compiled engine of snake_statics_core: its data layout, described once.
 *
 * Everything the compiled model, solver and sensitivity read or write about one sample lies in one block
 * of doubles whose fields are listed in BLOCK_FIELDS below (names, shapes in terms of the robot's n_joints);
 * the Python mirror (snake_statics_core/native/__init__.py) builds its numpy views from the same table,
 * which the module exports (block_fields), so the layout is written here and nowhere else. The robot is
 * one Robot struct, made once per parameter set (module.c: the Python type Robot); the loads of one sample
 * are one Loads struct. Statuses and the outcome of a solve are the enums below, which the module exports
 * by name (the Python enum SolveStatus mirrors them and checks itself against them on import).
 *
 * Units: SI (m, rad, N, kg); arrays row-major; "nj" joints, "nc" cables, "n" = nj + 1 links.
 */
#ifndef SNAKE_STATICS_ENGINE_H
#define SNAKE_STATICS_ENGINE_H

#include <stddef.h>
#include <stdint.h>

typedef ptrdiff_t idx;

/* One robot (constant for a parameter set; every array owned by the Python Robot object). */
typedef struct {
    idx nj, nc;                      /* joints (n_links - 1), cables */
    double L, R, tip_arm, m_tip;     /* link length, contact radius, distal centre to tip point [m]; tip mass [kg] */
    double base[3];                  /* the base link's centre in base_link [m], Eq. (18) */
    double *axes, *bends;            /* (nj, 3): a_k and b_k = a_k x z in the frame of link k */
    double *mass;                    /* (nj + 1): link masses [kg] (link 1, the base, carries none) */
    double *distal_mass;             /* (nj): sum_{i>k} m_i + m_tip [kg] */
    double *heights, *offsets;       /* (nj, nc): h_kj, d_kj [m] of cable j at joint k (0 where it does not cross) */
    idx *crossed;                    /* (nc): cable j crosses joints 0 .. crossed[j] - 1 (it ends on link crossed[j] + 1) */
    int massive;                     /* a link or the tip has mass: gravity acts */
} Robot;

/* The loads of one sample (pointers into the caller's rows). */
typedef struct {
    const double *T;                 /* (nc) tensions the cables carry at the base [N] */
    const double *g;                 /* (3) gravity in base_link [m/s^2] */
    const double *F, *M;             /* (3) tip force [N], tip moment [N m] in base_link, or NULL (none) */
    double mu;                       /* cable friction [1/rad] (0: none) */
} Loads;

/* The fields of one sample's block, in order. Dims: positive = that many; DIM_NJ = n_joints,
 * DIM_N = n_links, DIM_NJ3 = n_links + 2 (the backbone: base origin, link centres, tip). */
enum { DIM_NJ = -1, DIM_N = -2, DIM_NJ3 = -3 };
typedef struct { const char *name; int ndim; int dims[3]; const char *doc; } FieldSpec;

enum {
    F_H, F_HT, F_DT, F_BACKBONE, F_PATH, F_TAU, F_S, F_C, F_W, F_Q, F_GW, F_E, F_SLOPE, F_FACTORS, F_TIP_ARM, F_FW,
    F_ROTATIONS, F_POSITIONS, F_CONTACTS, F_TIP, F_FIRST, N_FIELDS
};

#define BLOCK_FIELDS_TABLE {                                                                                      \
    {"H", 2, {DIM_NJ, DIM_NJ, 0}, "d tau / d theta [N m/rad]"},                                                  \
    {"hT", 1, {DIM_NJ, 0, 0}, "sum_j h_kj T_j [N m]"},                                                           \
    {"dT", 1, {DIM_NJ, 0, 0}, "sum_j d_kj T_j [N m]"},                                                           \
    {"backbone", 2, {DIM_NJ3, 3, 0}, "base origin, link centres, tip [m]"},                                      \
    {"path", 2, {DIM_NJ3, 4, 0}, "the backbone's orientations (x, y, z, w): identity, the links', the tip's"},   \
    {"tau", 1, {DIM_NJ, 0, 0}, "joint residuals dV/dtheta [N m]"},                                               \
    {"s", 1, {DIM_NJ, 0, 0}, "sin(theta_k / 2)"},                                                                \
    {"c", 1, {DIM_NJ, 0, 0}, "cos(theta_k / 2)"},                                                                \
    {"w", 2, {DIM_NJ, 3, 0}, "rolling axes w_k = R_k a_k"},                                                      \
    {"Q", 2, {DIM_NJ, 3, 0}, "distal first moments sum_{i>k} m_i (p_i - c_k) (+ the tip's) [kg m]"},             \
    {"gw", 2, {DIM_NJ, 3, 0}, "g x w_k [m/s^2]"},                                                                \
    {"e", 2, {DIM_NJ, 3, 0}, "dc_k / dtheta_k [m/rad]"},                                                         \
    {"slope", 1, {DIM_NJ, 0, 0}, "the cable term of tau_k before friction [N m]"},                              \
    {"factors", 1, {DIM_NJ, 0, 0}, "cable friction factors exp(-mu sum_{m<k} |theta_m|) (with mu > 0)"},        \
    {"tip_arm", 2, {DIM_NJ, 3, 0}, "p_tip - c_k [m] (with a tip force)"},                                        \
    {"fw", 2, {DIM_NJ, 3, 0}, "F x w_k [N] (with a tip force)"},                                                 \
    {"rotations", 3, {DIM_N, 3, 3}, "link orientations R_i"},                                                    \
    {"positions", 2, {DIM_N, 3, 0}, "link centres p_i [m]"},                                                     \
    {"contacts", 2, {DIM_NJ, 3, 0}, "contact points c_k [m]"},                                                   \
    {"tip", 1, {3, 0, 0}, "the tip point [m]"},                                                                  \
    {"first", 2, {DIM_NJ, 3, 0}, "sum_{i>k} m_i p_i (+ the tip's) [kg m]"},                                      \
}

extern const FieldSpec BLOCK_FIELDS[N_FIELDS];

/* Pointers to the fields of one block. */
typedef struct {
    double *H, *hT, *dT, *backbone, *path, *tau, *s, *c, *w, *Q, *gw, *e, *slope, *fac, *arm, *fw, *rot, *pos,
        *con, *tip, *first;
} Block;

/* Where each field starts in a block of one robot's size (made once per call: the offsets of the table). */
typedef struct { idx nj, size, offset[N_FIELDS]; } Layout;

idx field_size(int field, idx nj);
idx block_size(idx nj);
Layout layout_of(idx nj);
Block block_at(double *base, const Layout *layout);

/* ---- what a solve ends with ----------------------------------------------------------------------------- */
enum Status {
    S_CONVERGED = 0,      /* an equilibrium inside the joint limits */
    S_NOT_CONVERGED = 1,  /* the iterations ran out */
    S_STUCK = 2,          /* neither the residual nor the potential could be reduced: no equilibrium found */
    S_DEGENERATE = 3,     /* no tension, no gravity and no tip load: the shape is undetermined */
    S_BAD_START = 4,      /* the start is not finite or not inside the joint limits */
    S_AT_LIMIT = 5,       /* the iteration converged onto a joint limit: no equilibrium inside */
    S_FAILED = 6,         /* the method stopped without settling where an equilibrium may exist (a defect of the
                           * method, not a statement about the equilibrium; the joint-friction step reports it) */
    N_STATUS
};
#define STATUS_NAMES {"converged", "not_converged", "stuck", "degenerate", "bad_start", "at_limit", "failed"}

/* One sample's outcome of a solve, a fixed record (40 bytes; the Python mirror, native.OUTCOME, is built from
 * OUTCOME_FIELDS, which the module exports: names, offsets and numpy type codes). */
typedef struct {
    int64_t status;                  /* enum Status */
    int64_t iterations;              /* Newton iterations, both runs counted */
    double last_step;                /* [rad] the last Newton step (the chord step where that ended it) */
    double residual;                 /* [N m] max |tau| at the end */
    uint8_t converged;               /* status == S_CONVERGED */
    uint8_t unstable;                /* converged to an unstable equilibrium */
    uint8_t positive;                /* H at the answer positive definite (a Cholesky factor exists) */
    uint8_t retried;                 /* the search for a stable equilibrium replaced the first answer */
    uint8_t pad[4];
} Outcome;

typedef struct { const char *name; size_t offset; const char *type; } OutcomeField;
#define OUTCOME_FIELDS_TABLE {                                                                                    \
    {"status", offsetof(Outcome, status), "<i8"}, {"iterations", offsetof(Outcome, iterations), "<i8"},          \
    {"last_step", offsetof(Outcome, last_step), "<f8"}, {"residual", offsetof(Outcome, residual), "<f8"},        \
    {"converged", offsetof(Outcome, converged), "?"}, {"unstable", offsetof(Outcome, unstable), "?"},            \
    {"positive", offsetof(Outcome, positive), "?"}, {"retried", offsetof(Outcome, retried), "?"},                \
}
#define N_OUTCOME_FIELDS 8

/* The settings of Newton's method (solvers/newton.py documents each). */
typedef struct {
    double xtol, final_step, limit;
    long max_iterations, max_backtracks;
    int stable_search;
} Options;

/* ---- model.c: the chain, the joint equations and what is read off them ----------------------------------- */
void tension_sums(const Robot *r, const double *T, double *hT, double *dT);
void chain_one(const Robot *r, const double *theta, Block *b);
void residual_one(const Robot *r, const Loads *l, const double *theta, Block *b);
void jacobian_one(const Robot *r, const Loads *l, const double *theta, const Block *b, double *H);
double potential_one(const Robot *r, const Loads *l, const Block *b);
void shape_one(const Robot *r, Block *b);
void quaternion_of(const double *m, double *q);
void tip_jacobian_one(const Robot *r, const Block *b, double *J);
void tension_jacobian_one(const Robot *r, const Block *b, int friction, double *D);
void cold_start(const Robot *r, const double *hT, const double *dT, double bound, double *theta);
idx backward_sweep(const Robot *r, const double *T, const double *fac, const double *G, const double *F,
                   const double *M, const double *guess, double *theta);
void gravity_start(const Robot *r, const Loads *l, double bound, double *theta, Block *b, double *scratch);

/* ---- linalg.c: small dense linear algebra ----------------------------------------------------------------- */
int cholesky(idx n, const double *A, double *L, double *col, double *inv);
int lu(idx n, const double *A, double *LU, idx *piv);
void minus_solve(idx n, const double *inv, const double *F, const idx *piv, const double *b, double *x);
double max_abs(idx n, const double *x);
double half_square(idx n, const double *x);
double symmetric_min_eigenvalue(idx n, const double *S, double *work);
int is_unstable(idx n, const double *H, double *work, idx *iwork);

/* ---- newton.c: one sample's solve ----------------------------------------------------------------------- */
typedef struct Work Work;
Work *work_new(idx nj);
void work_free(Work *w);
void solve_one(const Robot *r, const Loads *l, double *theta, int cold, const Options *o, Work *w, double *block,
               Outcome *out);

/* ---- sensitivity.c: input noise through the equilibrium (the analysis layer's) --------------------------- */
/* The inputs of one sample's sensitivity: its reported base orientation q_wb (x, y, z, w) and gravity in base_link,
 * the robot's base tilt (3, 3) or NULL, each cable's load-cell gain where its tension is not floored (NULL: all
 * 1), the tensions' variances (NULL: no covariance) and the orientation's covariance (NULL: none). */
typedef struct {
    const double *q, *g, *tilt, *active, *tension_variance, *orientation_covariance;
} Noise;

void rotation_of(const double *q, double *R);
idx sensitivity_work_size(idx nj, idx nc);
int sensitivity_one(const Robot *r, const Layout *lay, const double *block, int friction, const Noise *noise,
                    double *D, double *cov, double *work, idx *piv);
/* The inverse statics' sensitivities of one sample: d theta/d T, d p/d T, the tip compliance and its largest
 * eigenvalue (symmetric part). */
idx tip_sensitivity_work_size(idx nj, idx nc);
int tip_sensitivity_one(const Robot *r, const Layout *lay, const double *block, int friction, double *A, double *S,
                        double *C, double *lam, double *work, idx *piv);

#endif
