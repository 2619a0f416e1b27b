/* The Python entry points of the engine (snake_statics_core.native._engine). Every entry point checks what
 * it is given before it reads or writes a byte: each array's dtype (float64), contiguity (C order), number of
 * dimensions and every size it relies on, writability of the outputs, and that no output overlaps another
 * argument; a wrong call is a ValueError naming the argument, never a read or write out of bounds. The robot
 * is the Robot type below, made once per parameter set from its arrays (checked and copied). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"

/* ---- checked buffers ---------------------------------------------------------------------------------------- */

typedef struct {
    Py_buffer view;
    int held;
    const char *name;
    int output;
} Arg;

#define MAX_DIMS 3

/* The buffer of obj as a C-contiguous float64 array of exactly the given shape (dims[i] < 0: any size, which is
 * then written back; optional: None gives no buffer); 0, or -1 with a ValueError naming the argument. */
static int take(PyObject *obj, Arg *a, const char *name, int output, int optional, int ndim, Py_ssize_t *dims) {
    a->held = 0;
    a->name = name;
    a->output = output;
    if (obj == Py_None) {
        if (optional) return 0;
        PyErr_Format(PyExc_ValueError, "%s must be a float64 array, got None", name);
        return -1;
    }
    if (PyObject_GetBuffer(obj, &a->view, output ? PyBUF_RECORDS : PyBUF_RECORDS_RO) < 0) {
        PyErr_Clear();
        if (output && PyObject_GetBuffer(obj, &a->view, PyBUF_RECORDS_RO) == 0) {
            PyBuffer_Release(&a->view);
            PyErr_Format(PyExc_ValueError, "%s must be a writable array (it is an output)", name);
        } else {
            PyErr_Format(PyExc_ValueError, "%s must be a float64 array, got %.100s", name, Py_TYPE(obj)->tp_name);
        }
        return -1;
    }
    a->held = 1;
    const char *f = a->view.format ? a->view.format : "B";
    if (a->view.itemsize != 8 || !(strcmp(f, "d") == 0 || strcmp(f, "=d") == 0 || strcmp(f, "@d") == 0 ||
                                   (strcmp(f, "<d") == 0 && *(const char *)&(int){1} == 1))) {
        PyErr_Format(PyExc_ValueError, "%s must be float64 (native byte order), got format '%s' (%zd bytes an item)",
                     name, f, a->view.itemsize);
        return -1;
    }
    if (!PyBuffer_IsContiguous(&a->view, 'C')) {
        PyErr_Format(PyExc_ValueError, "%s must be C-contiguous (a non-contiguous view was given)", name);
        return -1;
    }
    if (a->view.ndim != ndim) {
        PyErr_Format(PyExc_ValueError, "%s must have %d dimension(s), got %d", name, ndim, a->view.ndim);
        return -1;
    }
    for (int d = 0; d < ndim; d++) {
        Py_ssize_t got = a->view.shape[d];
        if (dims[d] < 0) { dims[d] = got; continue; }
        if (got != dims[d]) {
            char want[96] = "(", have[96] = "(";
            for (int i = 0; i < ndim; i++) {
                char part[24];
                snprintf(part, sizeof part, i + 1 < ndim ? "%zd, " : (ndim == 1 ? "%zd,)" : "%zd)"),
                         dims[i] < 0 ? (Py_ssize_t)-1 : dims[i]);
                strncat(want, part, sizeof want - strlen(want) - 1);
                snprintf(part, sizeof part, i + 1 < ndim ? "%zd, " : (ndim == 1 ? "%zd,)" : "%zd)"), a->view.shape[i]);
                strncat(have, part, sizeof have - strlen(have) - 1);
            }
            PyErr_Format(PyExc_ValueError, "%s must have shape %s, got %s (dimension %d)", name, want, have, d);
            return -1;
        }
    }
    return 0;
}

static void release_all(Arg *a, int n) {
    for (int i = 0; i < n; i++)
        if (a[i].held) { PyBuffer_Release(&a[i].view); a[i].held = 0; }
}

/* No output may share memory with another argument. */
static int no_overlap(Arg *a, int n) {
    for (int i = 0; i < n; i++) {
        if (!a[i].held || !a[i].output || a[i].view.len == 0) continue;
        const char *lo = a[i].view.buf, *hi = lo + a[i].view.len;
        for (int j = 0; j < n; j++) {
            if (j == i || !a[j].held || a[j].view.len == 0) continue;
            const char *lo2 = a[j].view.buf, *hi2 = lo2 + a[j].view.len;
            if (lo < hi2 && lo2 < hi) {
                PyErr_Format(PyExc_ValueError, "%s must not share memory with %s", a[i].name, a[j].name);
                return -1;
            }
        }
    }
    return 0;
}

/* The buffer format numpy gives an array of the OUTCOME dtype (made at import from OUTCOME_FIELDS_TABLE; numpy
 * writes a gap between fields as 'x' pads, nothing for the record's trailing padding). */
static char outcome_format[512];

static int make_outcome_format(void) {
    static const OutcomeField fields[N_OUTCOME_FIELDS] = OUTCOME_FIELDS_TABLE;
    size_t at = 0, used = 0;
    int w = snprintf(outcome_format, sizeof outcome_format, "T{");
    if (w < 0) return -1;
    used = (size_t)w;
    for (int i = 0; i < N_OUTCOME_FIELDS; i++) {
        const char *t = fields[i].type;
        const char *code = strcmp(t, "<f8") == 0 ? "d" : strcmp(t, "?") == 0 ? "?" :
                           strcmp(t, "<i8") == 0 ? (sizeof(long) == 8 ? "l" : "q") : NULL;
        size_t size = strcmp(t, "?") == 0 ? 1 : 8;
        if (!code || fields[i].offset < at) return -1;
        if (fields[i].offset > at)
            w = snprintf(outcome_format + used, sizeof outcome_format - used, "%zux", fields[i].offset - at);
        else
            w = 0;
        if (w < 0 || (size_t)w >= sizeof outcome_format - used) return -1;
        used += (size_t)w;
        w = snprintf(outcome_format + used, sizeof outcome_format - used, "%s:%s:", code, fields[i].name);
        if (w < 0 || (size_t)w >= sizeof outcome_format - used) return -1;
        used += (size_t)w;
        at = fields[i].offset + size;
    }
    w = snprintf(outcome_format + used, sizeof outcome_format - used, "}");
    return w == 1 ? 0 : -1;
}

/* A writable, C-contiguous buffer of exactly n Outcome records: a numpy array of the OUTCOME dtype (n,), or the
 * same records seen as bytes (uint8, n * size). */
static int take_records(PyObject *obj, Arg *a, const char *name, Py_ssize_t n, size_t size) {
    a->held = 0;
    a->name = name;
    a->output = 1;
    if (obj == Py_None || PyObject_GetBuffer(obj, &a->view, PyBUF_RECORDS) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a writable array of %zd outcome records (dtype OUTCOME) or of "
                     "their %zu bytes each (uint8)", name, n, size);
        return -1;
    }
    a->held = 1;
    const char *f = a->view.format ? a->view.format : "B";
    const int as_bytes = a->view.itemsize == 1 && strcmp(f, "B") == 0 && a->view.len == n * (Py_ssize_t)size;
    const int as_records = a->view.itemsize == (Py_ssize_t)size && strcmp(f, outcome_format) == 0 &&
                           a->view.len == n * (Py_ssize_t)size;
    if (!(as_bytes || as_records) || a->view.ndim != 1 || !PyBuffer_IsContiguous(&a->view, 'C')) {
        PyErr_Format(PyExc_ValueError, "%s must be a one-dimensional C-contiguous array of %zd outcome records "
                     "(dtype OUTCOME, format '%s') or of their %zd bytes (uint8), got %zd bytes of format '%s' "
                     "(%zd bytes an item, %d dimension(s))", name, n, outcome_format, n * (Py_ssize_t)size,
                     a->view.len, f, a->view.itemsize, a->view.ndim);
        return -1;
    }
    return 0;
}

#define DATA(a) ((double *)(a).view.buf)
#define OPT(a) ((a).held ? (double *)(a).view.buf : NULL)

static int finite_scalar(double x, const char *name, double low, int open_low) {
    if (!isfinite(x) || (open_low ? !(x > low) : !(x >= low))) {
        PyErr_Format(PyExc_ValueError, "%s must be finite and %s %g, got %g", name, open_low ? ">" : ">=", low, x);
        return -1;
    }
    return 0;
}

/* ---- the Robot type ------------------------------------------------------------------------------------------- */

typedef struct {
    PyObject_HEAD
    Robot robot;
    double *mem;
    idx *crossed;
} RobotObject;

static void robot_dealloc(RobotObject *self) {
    free(self->mem);
    free(self->crossed);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *robot_new(PyTypeObject *type, PyObject *args, PyObject *kw) {
    static char *names[] = {"n_joints", "n_cables", "link_length", "contact_radius", "tip_arm", "tip_mass", "base",
                            "axes", "bends", "masses", "heights", "offsets", "crossed", NULL};
    Py_ssize_t nj, nc;
    double L, R, tip_arm, m_tip;
    PyObject *o[7];
    if (!PyArg_ParseTupleAndKeywords(args, kw, "nnddddOOOOOOO", names, &nj, &nc, &L, &R, &tip_arm, &m_tip, &o[0],
                                     &o[1], &o[2], &o[3], &o[4], &o[5], &o[6]))
        return NULL;
    if (nj < 1 || nj > 100000) return PyErr_Format(PyExc_ValueError, "n_joints must be in [1, 100000], got %zd", nj);
    if (nc < 1 || nc > 100000) return PyErr_Format(PyExc_ValueError, "n_cables must be in [1, 100000], got %zd", nc);
    if (finite_scalar(L, "link_length", 0.0, 1) < 0 || finite_scalar(R, "contact_radius", 0.0, 1) < 0 ||
        finite_scalar(m_tip, "tip_mass", 0.0, 0) < 0)
        return NULL;
    if (!isfinite(tip_arm)) return PyErr_Format(PyExc_ValueError, "tip_arm must be finite, got %g", tip_arm);
    Arg a[6];
    Py_ssize_t d_base[1] = {3}, d_axes[2] = {nj, 3}, d_bends[2] = {nj, 3}, d_mass[1] = {nj + 1},
               d_h[2] = {nj, nc}, d_d[2] = {nj, nc};
    memset(a, 0, sizeof a);
    if (take(o[0], &a[0], "base", 0, 0, 1, d_base) < 0 || take(o[1], &a[1], "axes", 0, 0, 2, d_axes) < 0 ||
        take(o[2], &a[2], "bends", 0, 0, 2, d_bends) < 0 || take(o[3], &a[3], "masses", 0, 0, 1, d_mass) < 0 ||
        take(o[4], &a[4], "heights", 0, 0, 2, d_h) < 0 || take(o[5], &a[5], "offsets", 0, 0, 2, d_d) < 0) {
        release_all(a, 6);
        return NULL;
    }
    PyObject *seq = PySequence_Fast(o[6], "crossed must be a sequence of integers (one per cable)");
    if (!seq) { release_all(a, 6); return NULL; }
    if (PySequence_Fast_GET_SIZE(seq) != nc) {
        PyErr_Format(PyExc_ValueError, "crossed must have one value per cable (%zd), got %zd", nc,
                     PySequence_Fast_GET_SIZE(seq));
        Py_DECREF(seq); release_all(a, 6);
        return NULL;
    }
    const idx size = 3 + 6 * nj + (nj + 1) + nj + 2 * nj * nc;
    double *mem = malloc((size_t)size * sizeof(double));
    idx *crossed = malloc((size_t)nc * sizeof(idx));
    if (!mem || !crossed) { free(mem); free(crossed); Py_DECREF(seq); release_all(a, 6); return PyErr_NoMemory(); }
    for (Py_ssize_t j = 0; j < nc; j++) {
        Py_ssize_t v = PyNumber_AsSsize_t(PySequence_Fast_GET_ITEM(seq, j), PyExc_OverflowError);
        if (v == -1 && PyErr_Occurred()) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "crossed[%zd] must be an integer", j);
            free(mem); free(crossed); Py_DECREF(seq); release_all(a, 6);
            return NULL;
        }
        if (v < 1 || v > nj) {
            PyErr_Format(PyExc_ValueError, "crossed[%zd] must be in [1, n_joints = %zd], got %zd", j, nj, v);
            free(mem); free(crossed); Py_DECREF(seq); release_all(a, 6);
            return NULL;
        }
        crossed[j] = v;
    }
    Py_DECREF(seq);
    double *q = mem;
    Robot rb;
    rb.nj = nj; rb.nc = nc; rb.L = L; rb.R = R; rb.tip_arm = tip_arm; rb.m_tip = m_tip;
    memcpy(rb.base, DATA(a[0]), 3 * sizeof(double));
    memcpy(q, DATA(a[0]), 3 * sizeof(double)); q += 3;           /* (kept for the finiteness check) */
    rb.axes = q; memcpy(q, DATA(a[1]), (size_t)(3 * nj) * sizeof(double)); q += 3 * nj;
    rb.bends = q; memcpy(q, DATA(a[2]), (size_t)(3 * nj) * sizeof(double)); q += 3 * nj;
    rb.mass = q; memcpy(q, DATA(a[3]), (size_t)(nj + 1) * sizeof(double)); q += nj + 1;
    rb.distal_mass = q; q += nj;
    rb.heights = q; memcpy(q, DATA(a[4]), (size_t)(nj * nc) * sizeof(double)); q += nj * nc;
    rb.offsets = q; memcpy(q, DATA(a[5]), (size_t)(nj * nc) * sizeof(double)); q += nj * nc;
    rb.crossed = crossed;
    release_all(a, 6);
    const char *bad = NULL;
    const idx before = 3 + 6 * nj + (nj + 1);             /* base, axes, bends, masses; then distal_mass, holes */
    for (idx i = 0; i < size && !bad; i++)
        if ((i < before || i >= before + nj) && !isfinite(mem[i])) bad = "every robot array must be finite";
    for (idx i = 0; i <= nj && !bad; i++) if (rb.mass[i] < 0.0) bad = "masses must be >= 0";
    if (bad) { free(mem); free(crossed); return PyErr_Format(PyExc_ValueError, "%s", bad); }
    double acc = 0.0;                                    /* sum_{i>k} m_i from the tip (as numpy's cumsum), + m_tip */
    rb.massive = m_tip > 0.0;
    for (idx k = nj - 1; k >= 0; k--) {
        acc += rb.mass[k + 1];
        rb.distal_mass[k] = acc + m_tip;
    }
    for (idx i = 0; i <= nj; i++) if (rb.mass[i] > 0.0) rb.massive = 1;
    RobotObject *self = (RobotObject *)type->tp_alloc(type, 0);
    if (!self) { free(mem); free(crossed); return NULL; }
    self->robot = rb;
    self->mem = mem;
    self->crossed = crossed;
    return (PyObject *)self;
}

static PyObject *robot_n_joints(RobotObject *self, void *c) { (void)c; return PyLong_FromSsize_t(self->robot.nj); }
static PyObject *robot_n_cables(RobotObject *self, void *c) { (void)c; return PyLong_FromSsize_t(self->robot.nc); }
static PyObject *robot_block_size(RobotObject *self, void *c) {
    (void)c;
    return PyLong_FromSsize_t(block_size(self->robot.nj));
}
static PyObject *robot_reduce(RobotObject *self, PyObject *unused) {
    (void)unused;
    PyErr_SetString(PyExc_TypeError, "an engine Robot is not pickled: pickle the RobotParams it was made from");
    (void)self;
    return NULL;
}

static PyGetSetDef robot_getset[] = {
    {"n_joints", (getter)robot_n_joints, NULL, "joints", NULL},
    {"n_cables", (getter)robot_n_cables, NULL, "cables", NULL},
    {"block_size", (getter)robot_block_size, NULL, "doubles in one sample's block", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyMethodDef robot_methods[] = {{"__reduce__", (PyCFunction)robot_reduce, METH_NOARGS, NULL},
                                      {NULL, NULL, 0, NULL}};

static PyTypeObject RobotType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "snake_statics_core.native._engine.Robot",
    .tp_basicsize = sizeof(RobotObject),
    .tp_dealloc = (destructor)robot_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One robot for the engine: Robot(n_joints, n_cables, link_length, contact_radius, tip_arm, tip_mass, "
              "base (3,), axes (nj, 3), bends (nj, 3), masses (nj + 1,), heights (nj, nc), offsets (nj, nc), "
              "crossed (nc ints)), every array checked and copied.",
    .tp_new = robot_new,
    .tp_getset = robot_getset,
    .tp_methods = robot_methods,
};

static const Robot *robot_of(PyObject *o) {
    if (!PyObject_TypeCheck(o, &RobotType)) {
        PyErr_Format(PyExc_ValueError, "robot must be an engine Robot, got %.100s", Py_TYPE(o)->tp_name);
        return NULL;
    }
    return &((RobotObject *)o)->robot;
}

/* ---- the Settings type: Newton's settings, checked once ------------------------------------------------------ */

typedef struct {
    PyObject_HEAD
    Options options;
} SettingsObject;

static PyObject *settings_new(PyTypeObject *type, PyObject *args, PyObject *kw) {
    static char *names[] = {"xtol", "final_step", "max_iterations", "max_backtracks", "limit", "stable_search", NULL};
    double xtol, final_step, limit;
    long max_it, max_bt;
    int stable_search;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "$ddlldp", names, &xtol, &final_step, &max_it, &max_bt, &limit,
                                     &stable_search))
        return NULL;
    if (finite_scalar(xtol, "xtol", 0.0, 1) < 0 || finite_scalar(final_step, "final_step", 0.0, 1) < 0 ||
        finite_scalar(limit, "limit", 0.0, 1) < 0)
        return NULL;
    if (limit > 0.5 * M_PI) return PyErr_Format(PyExc_ValueError, "limit must be at most pi/2, got %g", limit);
    if (max_it < 1) return PyErr_Format(PyExc_ValueError, "max_iterations must be >= 1, got %ld", max_it);
    if (max_bt < 1) return PyErr_Format(PyExc_ValueError, "max_backtracks must be >= 1, got %ld", max_bt);
    SettingsObject *self = (SettingsObject *)type->tp_alloc(type, 0);
    if (!self) return NULL;
    Options o = {xtol, final_step, limit, max_it, max_bt, stable_search};
    self->options = o;
    return (PyObject *)self;
}

static PyTypeObject SettingsType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "snake_statics_core.native._engine.Settings",
    .tp_basicsize = sizeof(SettingsObject),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Newton's settings: Settings(*, xtol, final_step, max_iterations, max_backtracks, limit, stable_search), "
              "checked once.",
    .tp_new = settings_new,
};

/* The loads of row i. */
static Loads loads_of(const Robot *r, Arg *T, Arg *g, Arg *F, Arg *M, double mu, Py_ssize_t i) {
    Loads l;
    l.T = T->held ? DATA(*T) + i * r->nc : NULL;
    l.g = DATA(*g) + 3 * i;
    l.F = F->held ? DATA(*F) + 3 * i : NULL;
    l.M = M->held ? DATA(*M) + 3 * i : NULL;
    l.mu = mu;
    return l;
}

/* ---- entry points ---------------------------------------------------------------------------------------------- */

static PyObject *block_fields(PyObject *self, PyObject *args) {
    (void)self;
    Py_ssize_t nj;
    if (!PyArg_ParseTuple(args, "n", &nj)) return NULL;
    if (nj < 1) return PyErr_Format(PyExc_ValueError, "n_joints must be >= 1, got %zd", nj);
    PyObject *out = PyTuple_New(N_FIELDS);
    if (!out) return NULL;
    for (int i = 0; i < N_FIELDS; i++) {
        const FieldSpec *f = &BLOCK_FIELDS[i];
        PyObject *shape = PyTuple_New(f->ndim);
        if (!shape) { Py_DECREF(out); return NULL; }
        for (int d = 0; d < f->ndim; d++) {
            int dim = f->dims[d];
            Py_ssize_t v = dim == DIM_NJ ? nj : dim == DIM_N ? nj + 1 : dim == DIM_NJ3 ? nj + 3 : dim;
            PyTuple_SET_ITEM(shape, d, PyLong_FromSsize_t(v));
        }
        PyObject *item = Py_BuildValue("(sNs)", f->name, shape, f->doc);
        if (!item) { Py_DECREF(out); return NULL; }
        PyTuple_SET_ITEM(out, i, item);
    }
    return out;
}

enum { LEVEL_CHAIN = 0, LEVEL_RESIDUAL = 1, LEVEL_JACOBIAN = 2, LEVEL_BOTH = 3 };

/* evaluate(robot, level, theta (B, nj), tensions (B, nc)|None, gravity (B, 3)|None, force|None, moment|None, mu,
 *          blocks (B, size)): level 0 the chain and the backbone's poses; 1 the tension sums, the residual's
 *          terms and the backbone's poses; 2 H from the terms already in the blocks (at the same theta); 3 the
 *          residual's terms, the backbone's poses and H. */
static PyObject *evaluate(PyObject *self, PyObject *args, PyObject *kw) {
    (void)self;
    static char *names[] = {"robot", "level", "theta", "tensions", "gravity", "force", "moment", "mu", "blocks", NULL};
    PyObject *ro, *o[6];
    int level;
    double mu;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OiOOOOOdO", names, &ro, &level, &o[0], &o[1], &o[2], &o[3], &o[4],
                                     &mu, &o[5]))
        return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    if (level < 0 || level > 3) return PyErr_Format(PyExc_ValueError, "level must be 0..3, got %d", level);
    if (finite_scalar(mu, "mu", 0.0, 0) < 0) return NULL;
    const int loads = level != LEVEL_CHAIN;
    Arg a[6];
    memset(a, 0, sizeof a);
    Py_ssize_t d_theta[2] = {-1, r->nj};
    if (take(o[0], &a[0], "theta", 0, 0, 2, d_theta) < 0) { release_all(a, 6); return NULL; }
    const Py_ssize_t B = d_theta[0];
    Py_ssize_t d_T[2] = {B, r->nc}, d_g[2] = {B, 3}, d_F[2] = {B, 3}, d_M[2] = {B, 3}, d_b[2] = {B, block_size(r->nj)};
    if (take(o[1], &a[1], "tensions", 0, !loads, 2, d_T) < 0 || take(o[2], &a[2], "gravity", 0, !loads, 2, d_g) < 0 ||
        take(o[3], &a[3], "force", 0, 1, 2, d_F) < 0 || take(o[4], &a[4], "moment", 0, 1, 2, d_M) < 0 ||
        take(o[5], &a[5], "blocks", 1, 0, 2, d_b) < 0 || no_overlap(a, 6) < 0) {
        release_all(a, 6);
        return NULL;
    }
    const Layout lay = layout_of(r->nj);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        const double *th = DATA(a[0]) + i * r->nj;
        double *base = DATA(a[5]) + i * lay.size;
        Block b = block_at(base, &lay);
        if (level == LEVEL_CHAIN) {
            chain_one(r, th, &b);
            shape_one(r, &b);
            continue;
        }
        Loads l = loads_of(r, &a[1], &a[2], &a[3], &a[4], mu, i);
        if (level != LEVEL_JACOBIAN) {
            tension_sums(r, l.T, b.hT, b.dT);
            residual_one(r, &l, th, &b);
            shape_one(r, &b);
        }
        if (level != LEVEL_RESIDUAL) jacobian_one(r, &l, th, &b, b.H);
    }
    Py_END_ALLOW_THREADS
    release_all(a, 6);
    Py_RETURN_NONE;
}

/* solve(robot, settings, tensions (B, nc), gravity (B, 3), force|None, moment|None, mu, theta (B, nj) in: starts
 *       (unless cold) out: answers, outcomes (B Outcome records: dtype OUTCOME, or their bytes, B * 40 uint8),
 *       blocks (B, size), cold) */
static PyObject *solve(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 11) return PyErr_Format(PyExc_ValueError, "solve takes 11 arguments (robot, settings, tensions, "
                                                           "gravity, force, moment, mu, theta, outcomes, blocks, cold), "
                                                           "got %zd", nargs);
    const Robot *r = robot_of(args[0]);
    if (!r) return NULL;
    if (!PyObject_TypeCheck(args[1], &SettingsType))
        return PyErr_Format(PyExc_ValueError, "settings must be an engine Settings, got %.100s",
                            Py_TYPE(args[1])->tp_name);
    const Options opt = ((SettingsObject *)args[1])->options;
    const double mu = PyFloat_AsDouble(args[6]);
    if (mu == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return PyErr_Format(PyExc_ValueError, "mu must be a number"); }
    if (finite_scalar(mu, "mu", 0.0, 0) < 0) return NULL;
    const int cold = PyObject_IsTrue(args[10]);
    if (cold < 0) return NULL;
    PyObject *const *o = args + 2;
    Arg a[7];
    memset(a, 0, sizeof a);
    Py_ssize_t d_T[2] = {-1, r->nc};
    if (take(o[0], &a[0], "tensions", 0, 0, 2, d_T) < 0) { release_all(a, 7); return NULL; }
    const Py_ssize_t B = d_T[0];
    Py_ssize_t d_g[2] = {B, 3}, d_F[2] = {B, 3}, d_M[2] = {B, 3}, d_th[2] = {B, r->nj},
               d_b[2] = {B, block_size(r->nj)};
    if (take(o[1], &a[1], "gravity", 0, 0, 2, d_g) < 0 || take(o[2], &a[2], "force", 0, 1, 2, d_F) < 0 ||
        take(o[3], &a[3], "moment", 0, 1, 2, d_M) < 0 || take(o[5], &a[4], "theta", 1, 0, 2, d_th) < 0 ||
        take_records(o[6], &a[5], "outcomes", B, sizeof(Outcome)) < 0 ||
        take(o[7], &a[6], "blocks", 1, 0, 2, d_b) < 0 || no_overlap(a, 7) < 0) {
        release_all(a, 7);
        return NULL;
    }
    Work *w = work_new(r->nj);
    if (!w) { release_all(a, 7); return PyErr_NoMemory(); }
    const idx size = block_size(r->nj);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) {
        Loads l = loads_of(r, &a[0], &a[1], &a[2], &a[3], mu, i);
        solve_one(r, &l, DATA(a[4]) + i * r->nj, cold, &opt, w, DATA(a[6]) + i * size, (Outcome *)a[5].view.buf + i);
    }
    Py_END_ALLOW_THREADS
    work_free(w);
    release_all(a, 7);
    Py_RETURN_NONE;
}

/* stability(H (B, n, n), unstable (B,)): 1.0 where the equilibrium of that Jacobian is unstable (linalg.c). */
static PyObject *stability(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *o[2];
    if (!PyArg_ParseTuple(args, "OO", &o[0], &o[1])) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_H[3] = {-1, -1, -1};
    if (take(o[0], &a[0], "H", 0, 0, 3, d_H) < 0) { release_all(a, 2); return NULL; }
    const Py_ssize_t B = d_H[0], n = d_H[1];
    if (d_H[2] != n || n < 1) {
        PyErr_Format(PyExc_ValueError, "H must hold square matrices (B, n, n), n >= 1, got (%zd, %zd, %zd)", B, n,
                     d_H[2]);
        release_all(a, 2);
        return NULL;
    }
    Py_ssize_t d_u[1] = {B};
    if (take(o[1], &a[1], "unstable", 1, 0, 1, d_u) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    double *work = malloc((size_t)(2 * n * n + 2 * n) * sizeof(double));
    idx *piv = malloc((size_t)n * sizeof(idx));
    if (!work || !piv) { free(work); free(piv); release_all(a, 2); return PyErr_NoMemory(); }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B; i++) DATA(a[1])[i] = is_unstable(n, DATA(a[0]) + i * n * n, work, piv);
    Py_END_ALLOW_THREADS
    free(work); free(piv);
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* sensitivity(robot, blocks (B, size), mu, orientation (B, 4), gravity (B, 3), tilt (3, 3)|None, active (B, nc)|None,
 *             tension_variance (nc,)|None, orientation_covariance (B, 3, 3)|None, D (B, nj, nu), cov (B, 6, 6)|None)
 * -> bool (False: an H is singular); nu = nc + 3 (sensitivity.c). cov needs tension_variance. */
static PyObject *sensitivity(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[9];
    double mu;
    if (!PyArg_ParseTuple(args, "OOdOOOOOOOO", &ro, &o[0], &mu, &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7],
                          &o[8]))
        return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    if (finite_scalar(mu, "mu", 0.0, 0) < 0) return NULL;
    const idx nj = r->nj, nc = r->nc, nu = nc + 3;
    Arg a[9];
    memset(a, 0, sizeof a);
    Py_ssize_t d_b[2] = {-1, block_size(nj)};
    if (take(o[0], &a[0], "blocks", 0, 0, 2, d_b) < 0) { release_all(a, 9); return NULL; }
    const Py_ssize_t B = d_b[0];
    Py_ssize_t d_q[2] = {B, 4}, d_g[2] = {B, 3}, d_tilt[2] = {3, 3}, d_act[2] = {B, nc}, d_var[1] = {nc},
               d_oc[3] = {B, 3, 3}, d_D[3] = {B, nj, nu}, d_C[3] = {B, 6, 6};
    if (take(o[1], &a[1], "orientation", 0, 0, 2, d_q) < 0 || take(o[2], &a[2], "gravity", 0, 0, 2, d_g) < 0 ||
        take(o[3], &a[3], "tilt", 0, 1, 2, d_tilt) < 0 || take(o[4], &a[4], "active", 0, 1, 2, d_act) < 0 ||
        take(o[5], &a[5], "tension_variance", 0, 1, 1, d_var) < 0 ||
        take(o[6], &a[6], "orientation_covariance", 0, 1, 3, d_oc) < 0 || take(o[7], &a[7], "D", 1, 0, 3, d_D) < 0 ||
        take(o[8], &a[8], "cov", 1, 1, 3, d_C) < 0 || no_overlap(a, 9) < 0) {
        release_all(a, 9);
        return NULL;
    }
    if (a[8].held && !a[5].held) {
        PyErr_SetString(PyExc_ValueError, "cov needs tension_variance (the covariance of the inputs)");
        release_all(a, 9);
        return NULL;
    }
    double *work = malloc((size_t)sensitivity_work_size(nj, nc) * sizeof(double));
    idx *piv = malloc((size_t)nj * sizeof(idx));
    if (!work || !piv) { free(work); free(piv); release_all(a, 9); return PyErr_NoMemory(); }
    int ok = 1;
    const Layout lay = layout_of(nj);
    const idx size = lay.size;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B && ok; i++) {
        const double *act = OPT(a[4]), *oc = OPT(a[6]);
        double *C = OPT(a[8]);
        Noise noise = {DATA(a[1]) + 4 * i, DATA(a[2]) + 3 * i, OPT(a[3]), act ? act + i * nc : NULL, OPT(a[5]),
                       oc ? oc + 9 * i : NULL};
        ok = sensitivity_one(r, &lay, DATA(a[0]) + i * size, mu != 0.0, &noise, DATA(a[7]) + i * nj * nu,
                             C ? C + 36 * i : NULL, work, piv) == 0;
    }
    Py_END_ALLOW_THREADS
    free(work); free(piv);
    release_all(a, 9);
    return PyBool_FromLong(ok);
}

/* tip_sensitivity(robot, blocks (B, size), mu, A (B, 3, nc), S (B, nj, nc), C (B, 3, 3), lam (B,)) -> bool (False:
 * an H is singular; the rows after it are not written): the inverse statics' sensitivities (sensitivity.c). */
static PyObject *tip_sensitivity(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[5];
    double mu;
    if (!PyArg_ParseTuple(args, "OOdOOOO", &ro, &o[0], &mu, &o[1], &o[2], &o[3], &o[4])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    if (finite_scalar(mu, "mu", 0.0, 0) < 0) return NULL;
    const idx nj = r->nj, nc = r->nc;
    Arg a[5];
    memset(a, 0, sizeof a);
    Py_ssize_t d_b[2] = {-1, block_size(nj)};
    if (take(o[0], &a[0], "blocks", 0, 0, 2, d_b) < 0) { release_all(a, 5); return NULL; }
    const Py_ssize_t B = d_b[0];
    Py_ssize_t d_A[3] = {B, 3, nc}, d_S[3] = {B, nj, nc}, d_C[3] = {B, 3, 3}, d_l[1] = {B};
    if (take(o[1], &a[1], "A", 1, 0, 3, d_A) < 0 || take(o[2], &a[2], "S", 1, 0, 3, d_S) < 0 ||
        take(o[3], &a[3], "C", 1, 0, 3, d_C) < 0 || take(o[4], &a[4], "lam", 1, 0, 1, d_l) < 0 ||
        no_overlap(a, 5) < 0) {
        release_all(a, 5);
        return NULL;
    }
    double *work = malloc((size_t)tip_sensitivity_work_size(nj, nc) * sizeof(double));
    idx *piv = malloc((size_t)nj * sizeof(idx));
    if (!work || !piv) { free(work); free(piv); release_all(a, 5); return PyErr_NoMemory(); }
    int ok = 1;
    const Layout lay = layout_of(nj);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < B && ok; i++)
        ok = tip_sensitivity_one(r, &lay, DATA(a[0]) + i * lay.size, mu != 0.0, DATA(a[1]) + i * 3 * nc,
                                 DATA(a[2]) + i * nj * nc, DATA(a[3]) + 9 * i, DATA(a[4]) + i, work, piv) == 0;
    Py_END_ALLOW_THREADS
    free(work); free(piv);
    release_all(a, 5);
    return PyBool_FromLong(ok);
}

/* tip_jacobian(robot, blocks (B, size), J (B, 6, nj)) */
static PyObject *tip_jacobian(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[2];
    if (!PyArg_ParseTuple(args, "OOO", &ro, &o[0], &o[1])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_b[2] = {-1, block_size(r->nj)};
    if (take(o[0], &a[0], "blocks", 0, 0, 2, d_b) < 0) { release_all(a, 2); return NULL; }
    Py_ssize_t d_J[3] = {d_b[0], 6, r->nj};
    if (take(o[1], &a[1], "J", 1, 0, 3, d_J) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    const Layout lay = layout_of(r->nj);
    for (Py_ssize_t i = 0; i < d_b[0]; i++) {
        Block b = block_at(DATA(a[0]) + i * lay.size, &lay);
        tip_jacobian_one(r, &b, DATA(a[1]) + i * 6 * r->nj);
    }
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* tension_jacobian(robot, blocks (B, size), mu, D (B, nj, nc)) */
static PyObject *tension_jacobian(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[2];
    double mu;
    if (!PyArg_ParseTuple(args, "OOdO", &ro, &o[0], &mu, &o[1])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    if (finite_scalar(mu, "mu", 0.0, 0) < 0) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_b[2] = {-1, block_size(r->nj)};
    if (take(o[0], &a[0], "blocks", 0, 0, 2, d_b) < 0) { release_all(a, 2); return NULL; }
    Py_ssize_t d_D[3] = {d_b[0], r->nj, r->nc};
    if (take(o[1], &a[1], "D", 1, 0, 3, d_D) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    const Layout lay = layout_of(r->nj);
    for (Py_ssize_t i = 0; i < d_b[0]; i++) {
        Block b = block_at(DATA(a[0]) + i * lay.size, &lay);
        tension_jacobian_one(r, &b, mu != 0.0, DATA(a[1]) + i * r->nj * r->nc);
    }
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* quaternions(R (B, 3, 3), q (B, 4)): unit (x, y, z, w), w >= 0, by Shepperd's method. */
static PyObject *quaternions(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *o[2];
    if (!PyArg_ParseTuple(args, "OO", &o[0], &o[1])) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_R[3] = {-1, 3, 3};
    if (take(o[0], &a[0], "R", 0, 0, 3, d_R) < 0) { release_all(a, 2); return NULL; }
    Py_ssize_t d_q[2] = {d_R[0], 4};
    if (take(o[1], &a[1], "q", 1, 0, 2, d_q) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    for (Py_ssize_t i = 0; i < d_R[0]; i++) quaternion_of(DATA(a[0]) + 9 * i, DATA(a[1]) + 4 * i);
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* rotations(q (B, 4), R (B, 3, 3)): the rotation matrices of unit quaternions (x, y, z, w). */
static PyObject *rotations(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *o[2];
    if (!PyArg_ParseTuple(args, "OO", &o[0], &o[1])) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_q[2] = {-1, 4};
    if (take(o[0], &a[0], "q", 0, 0, 2, d_q) < 0) { release_all(a, 2); return NULL; }
    Py_ssize_t d_R[3] = {d_q[0], 3, 3};
    if (take(o[1], &a[1], "R", 1, 0, 3, d_R) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    for (Py_ssize_t i = 0; i < d_q[0]; i++) rotation_of(DATA(a[0]) + 4 * i, DATA(a[1]) + 9 * i);
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* no_gravity_angles(robot, tensions (B, nc), theta (B, nj)): 2 atan2(sum_j d_kj T_j, sum_j h_kj T_j) per joint. */
static PyObject *no_gravity_angles(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[2];
    if (!PyArg_ParseTuple(args, "OOO", &ro, &o[0], &o[1])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    Arg a[2];
    memset(a, 0, sizeof a);
    Py_ssize_t d_T[2] = {-1, r->nc};
    if (take(o[0], &a[0], "tensions", 0, 0, 2, d_T) < 0) { release_all(a, 2); return NULL; }
    Py_ssize_t d_th[2] = {d_T[0], r->nj};
    if (take(o[1], &a[1], "theta", 1, 0, 2, d_th) < 0 || no_overlap(a, 2) < 0) { release_all(a, 2); return NULL; }
    double *sums = malloc((size_t)(2 * r->nj) * sizeof(double));
    if (!sums) { release_all(a, 2); return PyErr_NoMemory(); }
    for (Py_ssize_t i = 0; i < d_T[0]; i++) {
        tension_sums(r, DATA(a[0]) + i * r->nc, sums, sums + r->nj);
        cold_start(r, sums, sums + r->nj, INFINITY, DATA(a[1]) + i * r->nj);
    }
    free(sums);
    release_all(a, 2);
    Py_RETURN_NONE;
}

/* backward_sweep(robot, T (nc), fac (nj)|None, G (nj + 1, 3), F (3), M (3)|None, guess (nj), theta (nj)): the
 * paper's Algorithm 2 (model.c) into theta; returns 0 or the joint (1-based) whose Eq. (16) has no root. */
static PyObject *sweep(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[7];
    if (!PyArg_ParseTuple(args, "OOOOOOOO", &ro, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    Arg a[7];
    memset(a, 0, sizeof a);
    Py_ssize_t d_T[1] = {r->nc}, d_f[1] = {r->nj}, d_G[2] = {r->nj + 1, 3}, d_F[1] = {3}, d_M[1] = {3},
               d_g[1] = {r->nj}, d_th[1] = {r->nj};
    if (take(o[0], &a[0], "T", 0, 0, 1, d_T) < 0 || take(o[1], &a[1], "fac", 0, 1, 1, d_f) < 0 ||
        take(o[2], &a[2], "G", 0, 0, 2, d_G) < 0 || take(o[3], &a[3], "F", 0, 0, 1, d_F) < 0 ||
        take(o[4], &a[4], "M", 0, 1, 1, d_M) < 0 || take(o[5], &a[5], "guess", 0, 0, 1, d_g) < 0 ||
        take(o[6], &a[6], "theta", 1, 0, 1, d_th) < 0 || no_overlap(a, 7) < 0) {
        release_all(a, 7);
        return NULL;
    }
    idx failed = backward_sweep(r, DATA(a[0]), a[1].held ? DATA(a[1]) : NULL, DATA(a[2]), DATA(a[3]),
                                a[4].held ? DATA(a[4]) : NULL, DATA(a[5]), DATA(a[6]));
    release_all(a, 7);
    return PyLong_FromSsize_t((Py_ssize_t)failed);
}

/* potential(robot, theta (B, nj), tensions (B, nc), gravity (B, 3), force (B, 3)|None, V (B,)): V [J] at theta
 * (conservative loads: no cable friction, no tip moment). */
static PyObject *potential(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ro, *o[5];
    if (!PyArg_ParseTuple(args, "OOOOOO", &ro, &o[0], &o[1], &o[2], &o[3], &o[4])) return NULL;
    const Robot *r = robot_of(ro);
    if (!r) return NULL;
    Arg a[5];
    memset(a, 0, sizeof a);
    Py_ssize_t d_th[2] = {-1, r->nj};
    if (take(o[0], &a[0], "theta", 0, 0, 2, d_th) < 0) { release_all(a, 5); return NULL; }
    const Py_ssize_t B = d_th[0];
    Py_ssize_t d_T[2] = {B, r->nc}, d_g[2] = {B, 3}, d_F[2] = {B, 3}, d_V[1] = {B};
    if (take(o[1], &a[1], "tensions", 0, 0, 2, d_T) < 0 || take(o[2], &a[2], "gravity", 0, 0, 2, d_g) < 0 ||
        take(o[3], &a[3], "force", 0, 1, 2, d_F) < 0 || take(o[4], &a[4], "V", 1, 0, 1, d_V) < 0 ||
        no_overlap(a, 5) < 0) {
        release_all(a, 5);
        return NULL;
    }
    double *mem = malloc((size_t)block_size(r->nj) * sizeof(double));
    if (!mem) { release_all(a, 5); return PyErr_NoMemory(); }
    Arg none;
    memset(&none, 0, sizeof none);
    for (Py_ssize_t i = 0; i < B; i++) {
        Loads l = loads_of(r, &a[1], &a[2], &a[3], &none, 0.0, i);
        Layout lay = layout_of(r->nj);
        Block b = block_at(mem, &lay);
        tension_sums(r, l.T, b.hT, b.dT);
        residual_one(r, &l, DATA(a[0]) + i * r->nj, &b);
        DATA(a[4])[i] = potential_one(r, &l, &b);
    }
    free(mem);
    release_all(a, 5);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"block_fields", block_fields, METH_VARARGS, "The fields of one sample's block: ((name, shape, doc), ...)."},
    {"evaluate", (PyCFunction)(void (*)(void))evaluate, METH_VARARGS | METH_KEYWORDS,
     "The chain, the residual's terms and/or H of every row into its block."},
    {"solve", (PyCFunction)(void (*)(void))solve, METH_FASTCALL, "Newton's method on every row."},
    {"stability", stability, METH_VARARGS, "Whether equilibria of Jacobians H are unstable."},
    {"sensitivity", sensitivity, METH_VARARGS, "The input sensitivity and the tip covariance of every row."},
    {"tip_sensitivity", tip_sensitivity, METH_VARARGS,
     "d theta/d T, d p/d T, the tip compliance and its largest eigenvalue of every row (inverse statics)."},
    {"tip_jacobian", tip_jacobian, METH_VARARGS, "d(tip position, rotation) / d theta of every row."},
    {"tension_jacobian", tension_jacobian, METH_VARARGS, "d tau / d T of every row."},
    {"quaternions", quaternions, METH_VARARGS, "Unit quaternions of rotation matrices."},
    {"rotations", rotations, METH_VARARGS, "Rotation matrices of unit quaternions."},
    {"no_gravity_angles", no_gravity_angles, METH_VARARGS, "The shape without gravity (Eqs. (1)-(4))."},
    {"potential", potential, METH_VARARGS, "The potential V of every row."},
    {"backward_sweep", sweep, METH_VARARGS, "The paper's backward sweep (Algorithm 2) of one sample."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_engine",
                                    "The compiled engine of snake_statics_core (see snake_statics_core.native).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__engine(void) {
    if (PyType_Ready(&RobotType) < 0 || PyType_Ready(&SettingsType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&RobotType);
    if (PyModule_AddObject(m, "Robot", (PyObject *)&RobotType) < 0) { Py_DECREF(&RobotType); Py_DECREF(m); return NULL; }
    Py_INCREF(&SettingsType);
    if (PyModule_AddObject(m, "Settings", (PyObject *)&SettingsType) < 0) {
        Py_DECREF(&SettingsType); Py_DECREF(m); return NULL;
    }
    if (make_outcome_format() < 0) {
        PyErr_SetString(PyExc_ImportError, "snake_statics_core.native._engine: OUTCOME_FIELDS_TABLE has a field type "
                                           "or an order it cannot describe");
        Py_DECREF(m);
        return NULL;
    }
    static const char *status[] = STATUS_NAMES;
    static const OutcomeField outcome[N_OUTCOME_FIELDS] = OUTCOME_FIELDS_TABLE;
    PyObject *st = PyDict_New(), *inf = PyTuple_New(N_OUTCOME_FIELDS);
    if (!st || !inf) { Py_XDECREF(st); Py_XDECREF(inf); Py_DECREF(m); return NULL; }
    for (int i = 0; i < N_STATUS; i++) {
        PyObject *v = PyLong_FromLong(i);
        if (!v || PyDict_SetItemString(st, status[i], v) < 0) { Py_XDECREF(v); Py_DECREF(st); Py_DECREF(inf); Py_DECREF(m); return NULL; }
        Py_DECREF(v);
    }
    for (int i = 0; i < N_OUTCOME_FIELDS; i++)
        PyTuple_SET_ITEM(inf, i, Py_BuildValue("(sns)", outcome[i].name, (Py_ssize_t)outcome[i].offset, outcome[i].type));
    if (PyModule_AddObject(m, "STATUSES", st) < 0) { Py_DECREF(st); Py_DECREF(inf); Py_DECREF(m); return NULL; }
    if (PyModule_AddObject(m, "OUTCOME_FIELDS", inf) < 0) { Py_DECREF(inf); Py_DECREF(m); return NULL; }
    PyModule_AddIntConstant(m, "OUTCOME_SIZE", (long)sizeof(Outcome));
    PyModule_AddStringConstant(m, "OUTCOME_FORMAT", outcome_format);
    PyModule_AddIntConstant(m, "LEVEL_CHAIN", LEVEL_CHAIN);
    PyModule_AddIntConstant(m, "LEVEL_RESIDUAL", LEVEL_RESIDUAL);
    PyModule_AddIntConstant(m, "LEVEL_JACOBIAN", LEVEL_JACOBIAN);
    PyModule_AddIntConstant(m, "LEVEL_BOTH", LEVEL_BOTH);
    return m;
}
