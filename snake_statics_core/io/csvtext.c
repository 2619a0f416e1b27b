/* CSV text of float64 rows, for the writers of snake_statics_core.io.measured: each number as Python's
 * '%.17g' % x (17 significant digits, read back as the same double) or repr(x) writes it, through the same
 * function (PyOS_double_to_string, with the same arguments), so the bytes are those of the Python expression;
 * without the interpreter's per-number work (a Python float, a format tuple, a string per number).
 *
 * The array is taken through the buffer protocol (C-contiguous float64), as in model/kernel.c.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

/* rows(n_rows, n_columns, values (n_rows, n_columns) float64, shortest=False) -> list of str: each row's
 * numbers joined by commas, as '%.17g' % x writes them, or with shortest as repr(x) does (the shortest digits
 * that read back as the same double: PyOS_double_to_string 'r' with Py_DTSF_ADD_DOT_0, as float's repr). */
static PyObject *rows(PyObject *self, PyObject *args) {
    Py_ssize_t n, m;
    PyObject *o;
    int shortest = 0;
    if (!PyArg_ParseTuple(args, "nnO|p", &n, &m, &o, &shortest)) return NULL;
    const char code = shortest ? 'r' : 'g';
    const int precision = shortest ? 0 : 17, flags = shortest ? Py_DTSF_ADD_DOT_0 : 0;
    Py_buffer b;
    if (PyObject_GetBuffer(o, &b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (b.itemsize != (Py_ssize_t)sizeof(double) || !b.format || strcmp(b.format, "d") != 0) {
        PyBuffer_Release(&b);
        PyErr_SetString(PyExc_TypeError, "values must be a C-contiguous float64 array");
        return NULL;
    }
    if (n < 0 || m < 0 || b.len < n * m * (Py_ssize_t)sizeof(double)) {
        PyBuffer_Release(&b);
        PyErr_Format(PyExc_ValueError, "values holds %zd doubles, %zd needed", b.len / (Py_ssize_t)sizeof(double),
                     n * m);
        return NULL;
    }
    const double *v = (const double *)b.buf;
    PyObject *out = PyList_New(n);
    char *line = PyMem_Malloc((size_t)(m > 0 ? m : 1) * 32);   /* at most 24 characters a number, and a comma */
    if (!out || !line) {
        Py_XDECREF(out);
        PyMem_Free(line);
        PyBuffer_Release(&b);
        return PyErr_NoMemory();
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        size_t at = 0;
        for (Py_ssize_t j = 0; j < m; j++) {
            char *s = PyOS_double_to_string(v[i * m + j], code, precision, flags, NULL);
            if (!s) { Py_DECREF(out); PyMem_Free(line); PyBuffer_Release(&b); return NULL; }
            size_t len = strlen(s);
            if (j) line[at++] = ',';
            memcpy(line + at, s, len);
            at += len;
            PyMem_Free(s);
        }
        PyObject *text = PyUnicode_DecodeASCII(line, (Py_ssize_t)at, NULL);
        if (!text) { Py_DECREF(out); PyMem_Free(line); PyBuffer_Release(&b); return NULL; }
        PyList_SET_ITEM(out, i, text);
    }
    PyMem_Free(line);
    PyBuffer_Release(&b);
    return out;
}

static PyMethodDef methods[] = {
    {"rows", rows, METH_VARARGS, "Each row of a float64 array as '%.17g' (or repr) numbers joined by commas."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "csvtext",
                                    "CSV text of float64 rows (see snake_statics_core.io.measured).", -1, methods};

PyMODINIT_FUNC PyInit_csvtext(void) { return PyModule_Create(&module); }
