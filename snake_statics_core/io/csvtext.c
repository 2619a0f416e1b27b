/* CSV text of float64 rows, for the writers of snake_statics_core.io.measured: each number as Python's
 * '%.17g' % x (17 significant digits, read back as the same double) or repr(x) writes it, byte for byte;
 * without the interpreter's per-number work (a Python float, a format tuple, a string per number). repr's
 * digits, and '%.17g' outside [1e-5, 2^53), come from the function behind the Python expressions
 * (PyOS_double_to_string, with the same arguments); '%.17g' inside that range, where the solver's angles and
 * positions lie, from exact 128-bit integer arithmetic (g17_exact: the same correctly rounded digits at a
 * fifth of the cost).
 *
 * The array is taken through the buffer protocol (C-contiguous float64, checked), as in native/module.c.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#ifdef __SIZEOF_INT128__
/* '%.17g' of a double of magnitude in [1e-5, 2^53), exactly, without the big-number arithmetic of dtoa: such a
 * double is m 2^-s (m < 2^53, 0 <= s < 128) and its 17 significant digits are m 10^k / 2^s rounded half to even
 * (k = 16 - X, X its decimal exponent, 1 <= k <= 21), where m 10^k < 2^53 2^70 fits in 128 bits, so the quotient
 * and the remainder are exact and so is the rounding (dtoa's: correctly rounded, ties to even). The digits are
 * then laid out as Python's 'g' formatting does: trailing zeros dropped, fixed notation for -4 <= X < 17,
 * otherwise d.ddde-XX. Writes into out (at least 26 bytes) and returns the length; 0 where the number is
 * outside that range (zero, subnormal, not finite, tiny or huge), which the caller formats with dtoa. */
static int g17_exact(double x, char *out) {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    const int biased = (int)((bits >> 52) & 0x7ff);
    if (biased == 0 || biased == 0x7ff) return 0;             /* zero, subnormal, infinite or NaN */
    const int e2 = biased - 1023;                               /* x in [2^e2, 2^(e2+1)) */
    if (e2 > 52) return 0;                                      /* not m 2^-s with s >= 0 */
    int X = (int)floor(e2 * 0.30102999566398120);              /* the decimal exponent, or one less */
    if (X < -5) return 0;                                       /* 10^k would not fit beside m */
    const uint64_t m = (bits & ((UINT64_C(1) << 52) - 1)) | (UINT64_C(1) << 52);
    const int s = 52 - e2;                                      /* x = m 2^-s, 0 <= s <= 69 */
    static const uint64_t ten[] = {1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
                                   100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL,
                                   1000000000000ULL, 10000000000000ULL, 100000000000000ULL,
                                   1000000000000000ULL, 10000000000000000ULL, 100000000000000000ULL,
                                   1000000000000000000ULL, 10000000000000000000ULL};
    const uint64_t lo = ten[16], hi = ten[17];
    uint64_t q;
    for (;;) {
        const int k = 16 - X;                                   /* 1 <= k <= 21 */
        const unsigned __int128 p10 = k <= 19 ? (unsigned __int128)ten[k] : (unsigned __int128)ten[19] * ten[k - 19];
        const unsigned __int128 N = (unsigned __int128)m * p10;
        const unsigned __int128 Q = s ? N >> s : N;
        if (Q >= hi) { X++; continue; }                         /* the estimate was one low */
        q = (uint64_t)Q;
        if (s) {
            const unsigned __int128 r = N - (Q << s), half = (unsigned __int128)1 << (s - 1);
            if (r > half || (r == half && (q & 1))) q++;
        }
        break;
    }
    if (q >= hi) { q = lo; X++; }                               /* rounded up to the next power of ten */
    if (q < lo) return 0;                                       /* (cannot happen: x >= 10^X) */
    char digits[17];
    for (int i = 16; i >= 0; i--) { digits[i] = (char)('0' + q % 10); q /= 10; }
    int L = 17;
    while (L > 1 && digits[L - 1] == '0') L--;
    int at = 0;
    if (bits >> 63) out[at++] = '-';
    if (X >= 0 && X < 17) {                                     /* ddd.ddd */
        if (L <= X + 1) {
            memcpy(out + at, digits, (size_t)L); at += L;
            memset(out + at, '0', (size_t)(X + 1 - L)); at += X + 1 - L;
        } else {
            memcpy(out + at, digits, (size_t)(X + 1)); at += X + 1;
            out[at++] = '.';
            memcpy(out + at, digits + X + 1, (size_t)(L - X - 1)); at += L - X - 1;
        }
    } else if (X >= -4) {                                       /* 0.000ddd */
        out[at++] = '0'; out[at++] = '.';
        memset(out + at, '0', (size_t)(-X - 1)); at += -X - 1;
        memcpy(out + at, digits, (size_t)L); at += L;
    } else {                                                    /* d.ddde-05 */
        out[at++] = digits[0];
        if (L > 1) { out[at++] = '.'; memcpy(out + at, digits + 1, (size_t)(L - 1)); at += L - 1; }
        out[at++] = 'e'; out[at++] = '-';
        out[at++] = (char)('0' + (-X) / 10); out[at++] = (char)('0' + (-X) % 10);
    }
    return at;
}
#else
static int g17_exact(double x, char *out) { (void)x; (void)out; return 0; }
#endif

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
            if (j) line[at++] = ',';
            const int fast = shortest ? 0 : g17_exact(v[i * m + j], line + at);
            if (fast) { at += (size_t)fast; continue; }
            char *s = PyOS_double_to_string(v[i * m + j], code, precision, flags, NULL);
            if (!s) { Py_DECREF(out); PyMem_Free(line); PyBuffer_Release(&b); return NULL; }
            size_t len = strlen(s);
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
