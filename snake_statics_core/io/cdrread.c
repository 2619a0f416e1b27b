/* The reading of sensor_msgs/JointState from its CDR bytes (io/cdr.py, JointStateReader, documents it and is
 * its one caller): XCDR1 as rmw hands it over and rosbag2 stores it, the 4-byte encapsulation header (00 00
 * big-endian, 00 01 little-endian), then the fields aligned to their size from the payload's start; bytes after
 * the last field (a serialiser's padding) are ignored.
 *
 * joint_state(data) -> (sec, nanosec, frame_id, names, effort), effort the efforts' bytes as native float64;
 * position and velocity are skipped. Bytes that are no JointState are a ValueError naming the field. One call:
 * the node reads every tension message through it (the same checks, in the same order, as the Python reader
 * it replaced; tests/test_node.py and tests/test_replay.py hold it to rclpy's and rosbags' deserialisers).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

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

/* The string at pos (its length with the terminator, then its bytes) decoded as UTF-8 into *out; the position
 * after it, or -1 with a ValueError. */
static Py_ssize_t string_at(const Cdr *c, Py_ssize_t pos, const char *field, Py_ssize_t index, PyObject **out) {
    uint32_t n;
    char buf[48];
    if ((pos = count_at(c, pos, field, index, &n)) < 0) return -1;
    if (n == 0 || (Py_ssize_t)n > c->end - pos || c->p[pos + n - 1] != 0) {
        PyErr_Format(PyExc_ValueError, "JointState CDR: %s is not a terminated string inside the message",
                     field_name(buf, sizeof buf, field, index));
        return -1;
    }
    *out = PyUnicode_DecodeUTF8((const char *)c->p + pos, (Py_ssize_t)n - 1, NULL);
    if (*out == NULL) {
        if (PyErr_ExceptionMatches(PyExc_UnicodeDecodeError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "JointState CDR: %s is not UTF-8", field_name(buf, sizeof buf, field, index));
        }
        return -1;
    }
    return pos + n;
}

static PyObject *joint_state(PyObject *self, PyObject *arg) {
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    const unsigned char *b = view.buf;
    PyObject *frame = NULL, *names = NULL, *effort = NULL, *out = NULL;
    if (view.len < 12 || b[0] != 0 || (b[1] != 0 && b[1] != 1)) {
        PyErr_SetString(PyExc_ValueError,
                        "JointState CDR: not a CDR encapsulation header (00 00 or 00 01) and a stamp");
        goto done;
    }
    Cdr c = {b + 4, view.len - 4, b[1] == 1};
    const int32_t sec = (int32_t)u32_at(&c, 0);
    const uint32_t nanosec = u32_at(&c, 4);
    Py_ssize_t pos = string_at(&c, 8, "header.frame_id", -1, &frame);
    if (pos < 0) goto done;
    uint32_t n_names;
    if ((pos = count_at(&c, pos, "name", -1, &n_names)) < 0) goto done;
    if ((Py_ssize_t)n_names > c.end) {
        PyErr_SetString(PyExc_ValueError, "JointState CDR: name holds more strings than the message has bytes");
        goto done;
    }
    if ((names = PyList_New(n_names)) == NULL) goto done;
    for (uint32_t i = 0; i < n_names; i++) {
        PyObject *name;
        if ((pos = string_at(&c, pos, "name", (Py_ssize_t)i, &name)) < 0) goto done;
        PyList_SET_ITEM(names, i, name);
    }
    static const char *const fields[3] = {"position", "velocity", "effort"};
    for (int f = 0; f < 3; f++) {
        uint32_t n;
        if ((pos = count_at(&c, pos, fields[f], -1, &n)) < 0) goto done;
        if (n) pos = (pos + 7) & ~(Py_ssize_t)7;             /* the elements are 8-aligned; an empty sequence is not */
        if (n && (c.end - pos < 0 || (Py_ssize_t)n > (c.end - pos) / 8)) {
            PyErr_Format(PyExc_ValueError, "JointState CDR: %s holds more values than the message has bytes",
                         fields[f]);
            goto done;
        }
        if (f == 2) {
            if ((effort = PyBytes_FromStringAndSize(NULL, 8 * (Py_ssize_t)n)) == NULL) goto done;
            unsigned char *e = (unsigned char *)PyBytes_AS_STRING(effort);
            const unsigned char *src = c.p + pos;
            const uint16_t one = 1;
            const int native_little = *(const unsigned char *)&one == 1;
            if (c.little == native_little) {
                memcpy(e, src, 8 * (size_t)n);
            } else {
                for (uint32_t i = 0; i < n; i++)
                    for (int k = 0; k < 8; k++) e[8 * i + k] = src[8 * i + 7 - k];
            }
        }
        pos += 8 * (Py_ssize_t)n;
    }
    out = Py_BuildValue("(lkOOO)", (long)sec, (unsigned long)nanosec, frame, names, effort);
done:
    Py_XDECREF(frame);
    Py_XDECREF(names);
    Py_XDECREF(effort);
    PyBuffer_Release(&view);
    return out;
}

static PyMethodDef methods[] = {
    {"joint_state", joint_state, METH_O,
     "(sec, nanosec, frame_id, names, effort bytes as native float64) of a sensor_msgs/JointState's CDR bytes."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "cdrread", "Reading CDR messages (see io/cdr.py).", -1,
                                    methods};

PyMODINIT_FUNC PyInit_cdrread(void) { return PyModule_Create(&module); }
