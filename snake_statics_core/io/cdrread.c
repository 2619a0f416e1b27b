/* The reading of sensor_msgs/JointState from its CDR bytes (io/cdr.py and io/conversions.py document it and are
 * its callers): XCDR1 as rmw hands it over and rosbag2 stores it, the 4-byte encapsulation header (00 00
 * big-endian, 00 01 little-endian), then the fields aligned to their size from the payload's start; bytes after
 * the last field (a serialiser's padding) are ignored.
 *
 * tensions(data, cables, max_tension, out) -> (sec, nanosec): the cable tensions of a cable_tensions message
 * straight from its bytes, in cable order into out (one float64 per cable), without building the message: the
 * names are compared as bytes with the configured cables' (UTF-8), the efforts read in their byte order.
 * tensions_of(names, effort, cables, max_tension, out): the same from a message's fields (an rclpy or rosbags
 * message, or lists). Both run the one check of a tension message's content (pick below): names and efforts
 * of one length, no name twice, every configured cable named (a driver's other joints left alone), or one
 * effort per cable without names, every tension finite, >= 0 and at most max_tension; a message that fails it
 * raises Rejected(reason, detail), reason the key of snake_statics_core.errors.Rejection and detail what the
 * caller's message names (conversions.py forms it). Bytes that are no JointState raise Rejected("tensions_cdr",
 * text naming the field). The stamp is the caller's to check (one rule for every input, conversions.py).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

static PyObject *Rejected;          /* cdrread.Rejected(reason, detail), a ValueError */

typedef struct {
    const unsigned char *p;      /* the payload (after the encapsulation header) */
    Py_ssize_t end;              /* its length */
    int little;
} Cdr;

static uint32_t u32_at(const Cdr *c, Py_ssize_t pos) {
    const unsigned char *b = c->p + pos;
    return c->little ? (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24
                     : (uint32_t)b[3] | (uint32_t)b[2] << 8 | (uint32_t)b[1] << 16 | (uint32_t)b[0] << 24;
}

/* A field's name for an error message: field, or field[index] for index >= 0 (formatted into buf). */
static const char *field_name(char *buf, size_t size, const char *field, Py_ssize_t index) {
    if (index < 0) return field;
    snprintf(buf, size, "%s[%zd]", field, index);
    return buf;
}

/* The count (a uint32 aligned to 4) at pos; the position after it, or -1 with a ValueError. */
static Py_ssize_t count_at(const Cdr *c, Py_ssize_t pos, const char *field, Py_ssize_t index, uint32_t *n) {
    pos = (pos + 3) & ~(Py_ssize_t)3;
    if (pos + 4 > c->end) {
        char buf[48];
        PyErr_Format(PyExc_ValueError, "JointState CDR: cut short at %s", field_name(buf, sizeof buf, field, index));
        return -1;
    }
    *n = u32_at(c, pos);
    return pos + 4;
}

/* The string at pos (its length with the terminator, then its bytes, UTF-8) into *out (not decoded: checked);
 * the position after it, or -1 with a ValueError naming the field. */
typedef struct { const char *p; Py_ssize_t len; } Name;

static Py_ssize_t string_at(const Cdr *c, Py_ssize_t pos, const char *field, Py_ssize_t index, Name *out) {
    uint32_t n;
    char buf[48];
    if ((pos = count_at(c, pos, field, index, &n)) < 0) return -1;
    if (n == 0 || (Py_ssize_t)n > c->end - pos || c->p[pos + n - 1] != 0) {
        PyErr_Format(PyExc_ValueError, "JointState CDR: %s is not a terminated string inside the message",
                     field_name(buf, sizeof buf, field, index));
        return -1;
    }
    out->p = (const char *)c->p + pos;
    out->len = (Py_ssize_t)n - 1;
    int ascii = 1;                                       /* UTF-8: decoded to check only where not ASCII */
    for (Py_ssize_t k = 0; k < out->len && ascii; k++) ascii = (unsigned char)out->p[k] < 0x80;
    if (!ascii) {
        PyObject *check = PyUnicode_DecodeUTF8(out->p, out->len, NULL);
        if (!check) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "JointState CDR: %s is not UTF-8", field_name(buf, sizeof buf, field, index));
            return -1;
        }
        Py_DECREF(check);
    }
    return pos + n;
}

/* ---- the tension message ----------------------------------------------------------------------------------- */

static PyObject *names_list(const Name *names, Py_ssize_t n) {
    PyObject *out = PyList_New(n);
    if (!out) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *s = PyUnicode_DecodeUTF8(names[i].p, names[i].len, "replace");
        if (!s) { Py_DECREF(out); return NULL; }
        PyList_SET_ITEM(out, i, s);
    }
    return out;
}

static int reject(const char *reason, PyObject *detail) {
    if (detail) {
        PyObject *args = Py_BuildValue("(sN)", reason, detail);
        if (args) { PyErr_SetObject(Rejected, args); Py_DECREF(args); }
    }
    return -1;
}

static int same_name(const Name *a, PyObject *cable) {
    return PyBytes_GET_SIZE(cable) == a->len && memcmp(PyBytes_AS_STRING(cable), a->p, (size_t)a->len) == 0;
}

/* The one check of a tension message's content: names (n_names, possibly 0) and the efforts (value(i) the i-th
 * effort, n_values of them) against the configured cables; the tensions in cable order into out. 0, or -1 with
 * Rejected set. */
typedef double (*ValueAt)(const void *ctx, Py_ssize_t i);
static int pick(const Name *names, Py_ssize_t n_names, ValueAt value, const void *ctx, Py_ssize_t n_values,
                PyObject *cables, double max_tension, double *out) {
    const Py_ssize_t nc = PyTuple_GET_SIZE(cables);
    Py_ssize_t stack[16], *index = nc <= 16 ? stack : PyMem_Malloc((size_t)nc * sizeof(Py_ssize_t));
    if (!index) { PyErr_NoMemory(); return -1; }
    int rc = -1;
    if (n_names) {
        if (n_names != n_values) {
            rc = reject("tensions_fields", Py_BuildValue("(nn)", n_names, n_values));
            goto done;
        }
        int identity = n_names == nc;
        for (Py_ssize_t j = 0; j < nc && identity; j++) identity = same_name(&names[j], PyTuple_GET_ITEM(cables, j));
        if (identity) {
            for (Py_ssize_t j = 0; j < nc; j++) index[j] = j;
        } else {
            for (Py_ssize_t a = 0; a < n_names; a++)
                for (Py_ssize_t b = a + 1; b < n_names; b++)
                    if (names[a].len == names[b].len && memcmp(names[a].p, names[b].p, (size_t)names[a].len) == 0) {
                        rc = reject("tensions_names", names_list(names, n_names));
                        goto done;
                    }
            PyObject *missing = NULL;
            for (Py_ssize_t j = 0; j < nc; j++) {
                index[j] = -1;
                for (Py_ssize_t a = 0; a < n_names && index[j] < 0; a++)
                    if (same_name(&names[a], PyTuple_GET_ITEM(cables, j))) index[j] = a;
                if (index[j] < 0) {
                    if (!missing && !(missing = PyList_New(0))) goto done;
                    PyObject *c = PyUnicode_DecodeUTF8(PyBytes_AS_STRING(PyTuple_GET_ITEM(cables, j)),
                                                       PyBytes_GET_SIZE(PyTuple_GET_ITEM(cables, j)), "replace");
                    if (!c || PyList_Append(missing, c) < 0) { Py_XDECREF(c); Py_DECREF(missing); goto done; }
                    Py_DECREF(c);
                }
            }
            if (missing) {
                rc = reject("tensions_name_missing", Py_BuildValue("(NN)", missing, names_list(names, n_names)));
                goto done;
            }
        }
    } else {
        if (n_values != nc) {
            rc = reject("tensions_count", Py_BuildValue("(n)", n_values));
            goto done;
        }
        for (Py_ssize_t j = 0; j < nc; j++) index[j] = j;
    }
    int finite = 1, negative = 0, large = 0;
    for (Py_ssize_t j = 0; j < nc; j++) {
        const double t = value(ctx, index[j]);
        out[j] = t;
        if (!isfinite(t)) finite = 0;
        else if (t < 0.0) negative = 1;
        else if (t > max_tension) large = 1;
    }
    if (!finite || negative || large) {
        PyObject *values = PyList_New(nc);
        if (!values) goto done;
        for (Py_ssize_t j = 0; j < nc; j++) PyList_SET_ITEM(values, j, PyFloat_FromDouble(out[j]));
        rc = reject(!finite ? "tensions_not_finite" : negative ? "tensions_negative" : "tensions_out_of_range",
                    Py_BuildValue("(N)", values));
        goto done;
    }
    rc = 0;
done:
    if (index != stack) PyMem_Free(index);
    return rc;
}

typedef struct { const unsigned char *p; int swap; } Wire;     /* efforts as on the wire */
static double wire_value(const void *ctx, Py_ssize_t i) {
    const Wire *w = ctx;
    unsigned char b[8];
    if (w->swap) for (int k = 0; k < 8; k++) b[k] = w->p[8 * i + 7 - k];
    else memcpy(b, w->p + 8 * i, 8);
    double v;
    memcpy(&v, b, 8);
    return v;
}
static double array_value(const void *ctx, Py_ssize_t i) { return ((const double *)ctx)[i]; }

static int cables_and_out(PyObject *cables, PyObject *out_obj, Py_buffer *out) {
    if (!PyTuple_Check(cables)) { PyErr_SetString(PyExc_ValueError, "cables must be a tuple of bytes"); return -1; }
    for (Py_ssize_t j = 0; j < PyTuple_GET_SIZE(cables); j++)
        if (!PyBytes_Check(PyTuple_GET_ITEM(cables, j))) {
            PyErr_SetString(PyExc_ValueError, "cables must be a tuple of bytes");
            return -1;
        }
    if (PyObject_GetBuffer(out_obj, out, PyBUF_RECORDS) < 0) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "out must be a writable float64 array");
        return -1;
    }
    const char *f = out->format ? out->format : "B";
    if (out->itemsize != 8 || !(strcmp(f, "d") == 0 || strcmp(f, "=d") == 0) || !PyBuffer_IsContiguous(out, 'C') ||
        out->len != 8 * PyTuple_GET_SIZE(cables)) {
        PyErr_Format(PyExc_ValueError, "out must be a C-contiguous float64 array of one value per cable (%zd)",
                     PyTuple_GET_SIZE(cables));
        PyBuffer_Release(out);
        return -1;
    }
    return 0;
}

static PyObject *tensions(PyObject *self, PyObject *args) {
    PyObject *data_obj, *cables, *out_obj;
    double max_tension;
    if (!PyArg_ParseTuple(args, "OOdO", &data_obj, &cables, &max_tension, &out_obj)) return NULL;
    Py_buffer view, out;
    if (cables_and_out(cables, out_obj, &out) < 0) return NULL;
    if (PyObject_GetBuffer(data_obj, &view, PyBUF_SIMPLE) < 0) { PyBuffer_Release(&out); return NULL; }
    PyObject *result = NULL;
    Name stack[16], *names = stack;
    const unsigned char *b = view.buf;
    if (view.len < 12 || b[0] != 0 || (b[1] != 0 && b[1] != 1)) {
        reject("tensions_cdr", PyUnicode_FromString("JointState CDR: not a CDR encapsulation header (00 00 or 00 01) "
                                                    "and a stamp"));
        goto done;
    }
    Cdr c = {b + 4, view.len - 4, b[1] == 1};
    const int32_t sec = (int32_t)u32_at(&c, 0);
    const uint32_t nanosec = u32_at(&c, 4);
    uint32_t n;
    Name frame;
    Py_ssize_t pos = string_at(&c, 8, "header.frame_id", -1, &frame);
    if (pos < 0) goto cdr_error;
    uint32_t n_names;
    if ((pos = count_at(&c, pos, "name", -1, &n_names)) < 0) goto cdr_error;
    if ((Py_ssize_t)n_names > c.end) {
        PyErr_SetString(PyExc_ValueError, "JointState CDR: name holds more strings than the message has bytes");
        goto cdr_error;
    }
    if (n_names > 16 && !(names = PyMem_Malloc((size_t)n_names * sizeof(Name)))) { PyErr_NoMemory(); goto done; }
    for (uint32_t i = 0; i < n_names; i++)
        if ((pos = string_at(&c, pos, "name", (Py_ssize_t)i, &names[i])) < 0) goto cdr_error;
    static const char *const fields[3] = {"position", "velocity", "effort"};
    Wire wire = {NULL, 0};
    uint32_t n_effort = 0;
    for (int f = 0; f < 3; f++) {
        if ((pos = count_at(&c, pos, fields[f], -1, &n)) < 0) goto cdr_error;
        if (n) pos = (pos + 7) & ~(Py_ssize_t)7;             /* the elements are 8-aligned; an empty sequence is not */
        if (n && (c.end - pos < 0 || (Py_ssize_t)n > (c.end - pos) / 8)) {
            PyErr_Format(PyExc_ValueError, "JointState CDR: %s holds more values than the message has bytes",
                         fields[f]);
            goto cdr_error;
        }
        if (f == 2) {
            const uint16_t one = 1;
            wire.p = c.p + pos;
            wire.swap = c.little != (*(const unsigned char *)&one == 1);
            n_effort = n;
        }
        pos += 8 * (Py_ssize_t)n;
    }
    if (pick(names, n_names, wire_value, &wire, n_effort, cables, max_tension, out.buf) < 0) goto done;
    result = Py_BuildValue("(lk)", (long)sec, (unsigned long)nanosec);
    goto done;
cdr_error:                                           /* the ValueError naming the field, as tensions_cdr */
    {
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        PyErr_NormalizeException(&type, &value, &tb);
        PyObject *text = value ? PyObject_Str(value) : NULL;
        Py_XDECREF(type); Py_XDECREF(value); Py_XDECREF(tb);
        if (text) reject("tensions_cdr", text);
    }
done:
    if (names != stack) PyMem_Free(names);
    PyBuffer_Release(&view);
    PyBuffer_Release(&out);
    return result;
}

static PyObject *tensions_of(PyObject *self, PyObject *args) {
    PyObject *names_obj, *effort_obj, *cables, *out_obj;
    double max_tension;
    if (!PyArg_ParseTuple(args, "OOOdO", &names_obj, &effort_obj, &cables, &max_tension, &out_obj)) return NULL;
    Py_buffer out;
    if (cables_and_out(cables, out_obj, &out) < 0) return NULL;
    PyObject *names_seq = PySequence_Fast(names_obj, "cable_tensions: name must be a sequence of strings");
    PyObject *effort_seq = names_seq ? PySequence_Fast(effort_obj, "cable_tensions: effort must be a sequence of "
                                                                   "numbers") : NULL;
    Name stack[16], *names = stack;
    double dstack[16], *values = dstack;
    PyObject *result = NULL;
    if (!effort_seq) goto done;
    const Py_ssize_t n_names = PySequence_Fast_GET_SIZE(names_seq), n_values = PySequence_Fast_GET_SIZE(effort_seq);
    if ((n_names > 16 && !(names = PyMem_Malloc((size_t)n_names * sizeof(Name)))) ||
        (n_values > 16 && !(values = PyMem_Malloc((size_t)n_values * sizeof(double))))) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t i = 0; i < n_names; i++) {
        PyObject *s = PySequence_Fast_GET_ITEM(names_seq, i);
        if (!PyUnicode_Check(s) || !(names[i].p = PyUnicode_AsUTF8AndSize(s, &names[i].len))) {
            PyErr_Clear();
            reject("tensions_names", PyUnicode_FromFormat("cable_tensions: name[%zd] is not a string", i));
            goto done;
        }
    }
    for (Py_ssize_t i = 0; i < n_values; i++) {
        values[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(effort_seq, i));
        if (values[i] == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            reject("tensions_not_finite", PyUnicode_FromFormat("cable_tensions: effort[%zd] is not a number", i));
            goto done;
        }
    }
    if (pick(names, n_names, array_value, values, n_values, cables, max_tension, out.buf) < 0) goto done;
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (names != stack) PyMem_Free(names);
    if (values != dstack) PyMem_Free(values);
    Py_XDECREF(names_seq);
    Py_XDECREF(effort_seq);
    PyBuffer_Release(&out);
    return result;
}

static PyMethodDef methods[] = {
    {"tensions", tensions, METH_VARARGS,
     "tensions(data, cables, max_tension, out) -> (sec, nanosec): a cable_tensions message's tensions from its bytes."},
    {"tensions_of", tensions_of, METH_VARARGS,
     "tensions_of(names, effort, cables, max_tension, out): a cable_tensions message's tensions from its fields."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "cdrread", "Reading CDR messages (see io/cdr.py).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_cdrread(void) {
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Rejected = PyErr_NewExceptionWithDoc("cdrread.Rejected", "A tension message that fails its check: "
                                         "args (reason, detail).", PyExc_ValueError, NULL);
    if (!Rejected || PyModule_AddObject(m, "Rejected", Rejected) < 0) { Py_XDECREF(Rejected); Py_DECREF(m); return NULL; }
    Py_INCREF(Rejected);
    return m;
}
