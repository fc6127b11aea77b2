/*
 * _rotorstab_hill: compiled per-root kernels of the reduced Hill solve of
 * linear_models/hill_tracking.py (block-tridiagonal S, harmonics {1}).
 *
 * The Python side (linear_models.hill_tracking) is the documentation and the reference:
 * tridiagonal_log_derivative and _tridiagonal_null_couplings + hyper_vectors compute the
 * same quantities with numpy, and the tests compare both with the dense S of _s_matrix.
 * Every function loops over roots one at a time, so a root's value does not depend on
 * the rest of its batch (the bit-identical serial and pooled maps rest on that); the
 * build switches off floating-point contraction for the same reason.
 *
 * Layout (all C-contiguous, complex = two doubles): per root, rho (R) complex and
 * where (R) int64, the root's speed index; per speed (S speeds), om (S) double,
 * lam (S, m) complex, ab (S, m, p, p) complex, mk, ck, kk (S, p, p) complex: the k = +1
 * Fourier coefficients on the support (k = -1 are their conjugates); bvec (S, m, p)
 * complex; vy (S, m, nd) complex. Block n (0..2L) is the shift s_n = rho + i (n - L) Omega.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KERNEL_ABI 2

typedef double complex cplx;

static inline cplx recip(cplx z)
{
    double re = creal(z), im = cimag(z);
    double q = 1.0 / (re * re + im * im);
    return CMPLX(re * q, -im * q);
}

static inline cplx cmul(cplx a, cplx b)
{
    double ar = creal(a), ai = cimag(a), br = creal(b), bi = cimag(b);
    return CMPLX(ar * br - ai * bi, ar * bi + ai * br);
}

/* out = a @ b, a (p, q), b (q, r), row-major */
static void matmul(const cplx *a, const cplx *b, cplx *out, int p, int q, int r)
{
    for (int i = 0; i < p; i++)
        for (int j = 0; j < r; j++) {
            cplx acc = cmul(a[i * q], b[j]);
            for (int k = 1; k < q; k++)
                acc += cmul(a[i * q + k], b[k * r + j]);
            out[i * r + j] = acc;
        }
}

/* out = d^{-1} (p x p): closed form for p = 2, else Gauss-Jordan with partial pivoting;
 * a singular block gives inf / NaN. work: p * p. */
static void inverse(const cplx *d, cplx *out, int p, cplx *work)
{
    if (p == 2) {
        cplx q = recip(cmul(d[0], d[3]) - cmul(d[1], d[2]));
        out[0] = cmul(d[3], q);
        out[1] = -cmul(d[1], q);
        out[2] = -cmul(d[2], q);
        out[3] = cmul(d[0], q);
        return;
    }
    memcpy(work, d, sizeof(cplx) * p * p);
    for (int i = 0; i < p; i++)
        for (int j = 0; j < p; j++)
            out[i * p + j] = (i == j) ? 1.0 : 0.0;
    for (int c = 0; c < p; c++) {
        int piv = c;
        for (int i = c + 1; i < p; i++)
            if (cabs(work[i * p + c]) > cabs(work[piv * p + c]))
                piv = i;
        if (piv != c)
            for (int j = 0; j < p; j++) {
                cplx t = work[c * p + j];
                work[c * p + j] = work[piv * p + j];
                work[piv * p + j] = t;
                t = out[c * p + j];
                out[c * p + j] = out[piv * p + j];
                out[piv * p + j] = t;
            }
        cplx q = recip(work[c * p + c]);
        for (int j = 0; j < p; j++) {
            work[c * p + j] = cmul(work[c * p + j], q);
            out[c * p + j] = cmul(out[c * p + j], q);
        }
        for (int i = 0; i < p; i++) {
            if (i == c)
                continue;
            cplx f = work[i * p + c];
            for (int j = 0; j < p; j++) {
                work[i * p + j] -= cmul(f, work[c * p + j]);
                out[i * p + j] -= cmul(f, out[c * p + j]);
            }
        }
    }
}

/* R(s_n) (and R'(s_n) if dres), E_{+-1}(s_n) (and E'_{+-1}(s_n) if deu, ded) of one root;
 * returns sum_{n,k} 1 / (s_n - lambda_k). Arrays (nb, p, p). */
static cplx blocks(cplx rho, double om, const cplx *lam, const cplx *ab, const cplx *mk, const cplx *ck,
                   const cplx *kk, int L, int m, int p, cplx *res, cplx *dres, cplx *eu, cplx *deu, cplx *ed,
                   cplx *ded)
{
    int nb = 2 * L + 1, pp = p * p;
    cplx pole_sum = 0.0;
    memset(res, 0, sizeof(cplx) * nb * pp);
    if (dres)
        memset(dres, 0, sizeof(cplx) * nb * pp);
    for (int n = 0; n < nb; n++) {
        cplx s = rho + CMPLX(0.0, (double)(n - L) * om);
        cplx *rn = res + n * pp, *dn = dres ? dres + n * pp : NULL;
        for (int k = 0; k < m; k++) {
            cplx iv = recip(s - lam[k]);
            pole_sum += iv;
            const cplx *abk = ab + k * pp;
            for (int q = 0; q < pp; q++)
                rn[q] += cmul(abk[q], iv);
            if (dn) {
                cplx iv2 = cmul(iv, iv);
                for (int q = 0; q < pp; q++)
                    dn[q] -= cmul(abk[q], iv2);
            }
        }
        cplx s2 = cmul(s, s);
        for (int q = 0; q < pp; q++) {
            cplx a = mk[q], c = ck[q], kq = kk[q];
            eu[n * pp + q] = cmul(s2, a) + cmul(s, c) + kq;
            if (deu)
                deu[n * pp + q] = 2.0 * cmul(s, a) + c;
            a = conj(a);
            c = conj(c);
            kq = conj(kq);
            ed[n * pp + q] = cmul(s2, a) + cmul(s, c) + kq;
            if (ded)
                ded[n * pp + q] = 2.0 * cmul(s, a) + c;
        }
    }
    return pole_sum;
}

/* d/drho log(det S prod (s_n - lambda_k)) of one root (see tridiagonal_log_derivative). */
static cplx log_derivative_one(cplx rho, double om, const cplx *lam, const cplx *ab, const cplx *mk,
                               const cplx *ck, const cplx *kk, int L, int m, int p, cplx *ws)
{
    int nb = 2 * L + 1, pp = p * p;
    cplx *res = ws, *dres = res + nb * pp, *eu = dres + nb * pp, *deu = eu + nb * pp, *ed = deu + nb * pp,
         *ded = ed + nb * pp;
    cplx *c = ded + nb * pp, *dc = c + pp, *b = dc + pp, *db = b + pp, *x = db + pp, *dx = x + pp,
         *d = dx + pp, *dd = d + pp, *dinv = dd + pp, *t1 = dinv + pp, *t2 = t1 + pp, *inv_ws = t2 + pp;
    cplx total = blocks(rho, om, lam, ab, mk, ck, kk, L, m, p, res, dres, eu, deu, ed, ded);
    for (int n = 1; n < nb; n++) {
        /* C_{n-1} = R_{n-1} E_{-1}(s_n), B_{n-1} = R_n E_1(s_{n-1}) and their derivatives */
        matmul(res + (n - 1) * pp, ed + n * pp, c, p, p, p);
        matmul(dres + (n - 1) * pp, ed + n * pp, dc, p, p, p);
        matmul(res + (n - 1) * pp, ded + n * pp, t1, p, p, p);
        for (int q = 0; q < pp; q++)
            dc[q] += t1[q];
        matmul(res + n * pp, eu + (n - 1) * pp, b, p, p, p);
        matmul(dres + n * pp, eu + (n - 1) * pp, db, p, p, p);
        matmul(res + n * pp, deu + (n - 1) * pp, t1, p, p, p);
        for (int q = 0; q < pp; q++)
            db[q] += t1[q];
        if (n == 1) { /* D_0 = I, D_0' = 0 */
            memcpy(x, c, sizeof(cplx) * pp);
            memcpy(dx, dc, sizeof(cplx) * pp);
        } else {
            matmul(dinv, c, x, p, p, p);
            matmul(dd, x, t1, p, p, p);
            for (int q = 0; q < pp; q++)
                dc[q] -= t1[q];
            matmul(dinv, dc, dx, p, p, p);
        }
        matmul(b, x, t1, p, p, p);
        matmul(db, x, dd, p, p, p);
        matmul(b, dx, t2, p, p, p);
        for (int i = 0; i < p; i++)
            for (int j = 0; j < p; j++) {
                d[i * p + j] = ((i == j) ? 1.0 : 0.0) - t1[i * p + j];
                dd[i * p + j] = -dd[i * p + j] - t2[i * p + j];
            }
        inverse(d, dinv, p, inv_ws);
        for (int i = 0; i < p; i++)
            for (int j = 0; j < p; j++)
                total += cmul(dinv[i * p + j], dd[j * p + i]);
    }
    return total;
}

static size_t log_derivative_ws(int L, int p)
{
    return ((size_t)6 * (2 * (size_t)L + 1) + 12) * (size_t)p * (size_t)p;
}

/* Unit hyper-vector u (nb, 2 nd) and spill of one root (see hyper_vectors). */
static double hyper_vector_one(cplx rho, double om, const cplx *lam, const cplx *ab, const cplx *bvec,
                               const cplx *vy, const cplx *mk, const cplx *ck, const cplx *kk, int L, int m, int p,
                               int nd, cplx *u, cplx *ws)
{
    int nb = 2 * L + 1, pp = p * p;
    cplx *res = ws, *eu = res + nb * pp, *ed = eu + nb * pp, *cs = ed + nb * pp, *dinv = cs + nb * pp,
         *y = dinv + nb * pp, *w = y + nb * p, *f = w + nb * p, *b = f + nb * p, *t1 = b + pp, *t2 = t1 + pp,
         *z = t2 + pp, *z2 = z + p, *v = z2 + p, *inv_ws = v + nd;
    blocks(rho, om, lam, ab, mk, ck, kk, L, m, p, res, NULL, eu, NULL, ed, NULL);
    /* forward: D_0 = I, y_0 = 1; D_n = I - B_{n-1} D_{n-1}^{-1} C_{n-1}, y_n = 1 - B_{n-1} D_{n-1}^{-1} y_{n-1} */
    for (int i = 0; i < p; i++) {
        y[i] = 1.0;
        for (int j = 0; j < p; j++)
            dinv[i * p + j] = (i == j) ? 1.0 : 0.0;
    }
    for (int n = 1; n < nb; n++) { /* C_{n-1} kept for the back substitution */
        cplx *c = cs + (n - 1) * pp;
        matmul(res + (n - 1) * pp, ed + n * pp, c, p, p, p);
        matmul(res + n * pp, eu + (n - 1) * pp, b, p, p, p);
        matmul(dinv + (n - 1) * pp, c, t1, p, p, p);
        matmul(b, t1, t2, p, p, p);
        for (int i = 0; i < p; i++)
            for (int j = 0; j < p; j++)
                t1[i * p + j] = ((i == j) ? 1.0 : 0.0) - t2[i * p + j];
        inverse(t1, dinv + n * pp, p, inv_ws);
        matmul(dinv + (n - 1) * pp, y + (n - 1) * p, z, p, p, 1);
        matmul(b, z, z2, p, p, 1);
        for (int i = 0; i < p; i++)
            y[n * p + i] = 1.0 - z2[i];
    }
    /* back substitution: w_{nb-1} = D^{-1} y; w_n = D_n^{-1} (y_n - C_n w_{n+1}), D_0 = I */
    matmul(dinv + (nb - 1) * pp, y + (nb - 1) * p, w + (nb - 1) * p, p, p, 1);
    for (int n = nb - 2; n >= 0; n--) {
        matmul(cs + n * pp, w + (n + 1) * p, z, p, p, 1);
        for (int i = 0; i < p; i++)
            z[i] = y[n * p + i] - z[i];
        if (n == 0)
            memcpy(w, z, sizeof(cplx) * p);
        else
            matmul(dinv + n * pp, z, w + n * p, p, p, 1);
    }
    /* couplings f_n = E_1(s_{n-1}) w_{n-1} + E_{-1}(s_{n+1}) w_{n+1}; spill out of |n| <= L */
    memset(f, 0, sizeof(cplx) * nb * p);
    for (int n = 0; n < nb; n++) {
        if (n > 0) {
            matmul(eu + (n - 1) * pp, w + (n - 1) * p, z, p, p, 1);
            for (int i = 0; i < p; i++)
                f[n * p + i] += z[i];
        }
        if (n < nb - 1) {
            matmul(ed + (n + 1) * pp, w + (n + 1) * p, z, p, p, 1);
            for (int i = 0; i < p; i++)
                f[n * p + i] += z[i];
        }
    }
    double out2 = 0.0, in2 = 0.0;
    matmul(eu + (nb - 1) * pp, w + (nb - 1) * p, z, p, p, 1);
    for (int i = 0; i < p; i++)
        out2 += creal(z[i]) * creal(z[i]) + cimag(z[i]) * cimag(z[i]);
    matmul(ed, w, z, p, p, 1);
    for (int i = 0; i < p; i++)
        out2 += creal(z[i]) * creal(z[i]) + cimag(z[i]) * cimag(z[i]);
    for (int q = 0; q < nb * p; q++)
        in2 += creal(f[q]) * creal(f[q]) + cimag(f[q]) * cimag(f[q]);
    double spill = in2 > 0.0 ? sqrt(out2) / sqrt(in2) : 0.0;
    /* v_n = -sum_k vy_k (b_k . f_n) / (s_n - lambda_k), u_n = (v_n, s_n v_n), unit norm */
    double nrm2 = 0.0;
    for (int n = 0; n < nb; n++) {
        cplx s = rho + CMPLX(0.0, (double)(n - L) * om);
        double ws2 = 1.0 + creal(s) * creal(s) + cimag(s) * cimag(s);
        memset(v, 0, sizeof(cplx) * nd);
        for (int k = 0; k < m; k++) {
            cplx bf = cmul(bvec[k * p], f[n * p]);
            for (int i = 1; i < p; i++)
                bf += cmul(bvec[k * p + i], f[n * p + i]);
            cplx coef = cmul(bf, recip(s - lam[k]));
            const cplx *vk = vy + (size_t)k * nd;
            for (int q = 0; q < nd; q++)
                v[q] -= cmul(coef, vk[q]);
        }
        cplx *un = u + (size_t)n * 2 * nd;
        for (int q = 0; q < nd; q++) {
            un[q] = v[q];
            un[nd + q] = cmul(s, v[q]);
            nrm2 += (creal(v[q]) * creal(v[q]) + cimag(v[q]) * cimag(v[q])) * ws2;
        }
    }
    double inv_nrm = 1.0 / sqrt(nrm2);
    for (int q = 0; q < nb * 2 * nd; q++)
        u[q] *= inv_nrm;
    return spill;
}

static size_t hyper_vector_ws(int L, int p, int nd)
{
    size_t nb = 2 * (size_t)L + 1, pp = (size_t)p * (size_t)p;
    return 5 * nb * pp + 3 * nb * (size_t)p + 4 * pp + 2 * (size_t)p + (size_t)nd;
}

/* -- Python wrappers ----------------------------------------------------------------------
 * Every argument is a C-contiguous buffer of the stated type (complex128 'Zd', float64 'd',
 * int64 'l'/'q'), its size checked against the declared dimensions with overflow-safe
 * products, every speed index checked against the range, and the dimensions bounded
 * (MAX_*): bad arguments raise ValueError / TypeError / IndexError, never touch memory
 * outside the buffers. */

#define MAX_L (1 << 12)
#define MAX_P (1 << 10)
#define MAX_M (1 << 20)

enum kind { COMPLEX, REAL, INDEX };

typedef struct {
    Py_buffer view[12];
    int n;
} buffers;

static void release(buffers *b)
{
    for (int i = 0; i < b->n; i++)
        PyBuffer_Release(&b->view[i]);
    b->n = 0;
}

/* items = product of the factors, or -1 on overflow */
static Py_ssize_t product(Py_ssize_t a, Py_ssize_t b, Py_ssize_t c, Py_ssize_t d)
{
    Py_ssize_t f[4] = {a, b, c, d}, out = 1;
    for (int i = 0; i < 4; i++) {
        if (f[i] < 0 || (f[i] != 0 && out > PY_SSIZE_T_MAX / 16 / f[i]))
            return -1;
        out *= f[i];
    }
    return out;
}

/* Acquire obj's buffer into b (kind, writable); NULL (with an exception) on a wrong type or layout. */
static Py_buffer *acquire(buffers *b, PyObject *obj, enum kind k, int writable, const char *name)
{
    Py_buffer *v = &b->view[b->n];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, v, flags) < 0) {
        PyErr_Format(PyExc_TypeError, "_rotorstab_hill: %s must be a C-contiguous%s array", name,
                     writable ? " writable" : "");
        return NULL;
    }
    b->n++;
    const char *f = v->format ? v->format : "B";
    if (*f == '@' || *f == '=')
        f++;
    int ok = (k == COMPLEX && v->itemsize == 16 && strcmp(f, "Zd") == 0)
             || (k == REAL && v->itemsize == 8 && strcmp(f, "d") == 0)
             || (k == INDEX && v->itemsize == 8 && (strcmp(f, "l") == 0 || strcmp(f, "q") == 0));
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "_rotorstab_hill: %s has format '%s' (itemsize %zd), expected %s", name,
                     v->format ? v->format : "B", v->itemsize,
                     k == COMPLEX ? "complex128" : (k == REAL ? "float64" : "int64"));
        return NULL;
    }
    return v;
}

static int sized(Py_buffer *v, Py_ssize_t items, const char *name)
{
    if (items < 0) {
        PyErr_Format(PyExc_ValueError, "_rotorstab_hill: the size of %s overflows", name);
        return 0;
    }
    if (v->len != items * v->itemsize) {
        PyErr_Format(PyExc_ValueError, "_rotorstab_hill: %s has %zd bytes, expected %zd", name, v->len,
                     items * v->itemsize);
        return 0;
    }
    return 1;
}

static int check_dims(int L, int m, int p, int nd)
{
    if (L < 1 || L > MAX_L || m < 1 || m > MAX_M || p < 1 || p > MAX_P || nd < 1 || nd > MAX_M) {
        PyErr_Format(PyExc_ValueError,
                     "_rotorstab_hill: L = %d, m = %d, p = %d, nd = %d outside 1..%d, 1..%d, 1..%d, 1..%d", L, m, p,
                     nd, MAX_L, MAX_M, MAX_P, MAX_M);
        return 0;
    }
    return 1;
}

static int check_index(Py_buffer *b, Py_ssize_t nr, Py_ssize_t ns)
{
    const long long *w = b->buf;
    for (Py_ssize_t i = 0; i < nr; i++)
        if (w[i] < 0 || w[i] >= ns) {
            PyErr_Format(PyExc_IndexError, "_rotorstab_hill: where[%zd] = %lld outside 0..%zd", i, w[i], ns - 1);
            return 0;
        }
    return 1;
}

static PyObject *py_log_derivative(PyObject *self, PyObject *args)
{
    PyObject *o_rho, *o_wh, *o_om, *o_lam, *o_ab, *o_mk, *o_ck, *o_kk, *o_out;
    int L, m, p;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOiii", &o_rho, &o_wh, &o_om, &o_lam, &o_ab, &o_mk, &o_ck, &o_kk, &o_out,
                          &L, &m, &p))
        return NULL;
    buffers b = {.n = 0};
    PyObject *ret = NULL;
    Py_buffer *rho, *wh, *om, *lam, *ab, *mk, *ck, *kk, *out;
    if (!check_dims(L, m, p, 1) || !(rho = acquire(&b, o_rho, COMPLEX, 0, "rho"))
        || !(wh = acquire(&b, o_wh, INDEX, 0, "where")) || !(om = acquire(&b, o_om, REAL, 0, "om"))
        || !(lam = acquire(&b, o_lam, COMPLEX, 0, "lam")) || !(ab = acquire(&b, o_ab, COMPLEX, 0, "ab"))
        || !(mk = acquire(&b, o_mk, COMPLEX, 0, "mk")) || !(ck = acquire(&b, o_ck, COMPLEX, 0, "ck"))
        || !(kk = acquire(&b, o_kk, COMPLEX, 0, "kk")) || !(out = acquire(&b, o_out, COMPLEX, 1, "out")))
        goto done;
    Py_ssize_t nr = rho->len / rho->itemsize, ns = om->len / om->itemsize;
    if (!(sized(wh, nr, "where") && sized(lam, product(ns, m, 1, 1), "lam") && sized(ab, product(ns, m, p, p), "ab")
          && sized(mk, product(ns, p, p, 1), "mk") && sized(ck, product(ns, p, p, 1), "ck")
          && sized(kk, product(ns, p, p, 1), "kk") && sized(out, nr, "out") && check_index(wh, nr, ns)))
        goto done;
    cplx *ws = malloc(sizeof(cplx) * log_derivative_ws(L, p));
    if (!ws) {
        PyErr_NoMemory();
        goto done;
    }
    const cplx *r = rho->buf, *lm = lam->buf, *a = ab->buf, *m1 = mk->buf, *c1 = ck->buf, *k1 = kk->buf;
    const double *o = om->buf;
    const long long *w = wh->buf;
    cplx *res = out->buf;
    size_t mpp = (size_t)m * p * p, pp = (size_t)p * p;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < nr; i++) {
        size_t j = (size_t)w[i];
        res[i] = log_derivative_one(r[i], o[j], lm + j * m, a + j * mpp, m1 + j * pp, c1 + j * pp, k1 + j * pp, L,
                                    m, p, ws);
    }
    Py_END_ALLOW_THREADS
    free(ws);
    ret = Py_None;
    Py_INCREF(ret);
done:
    release(&b);
    return ret;
}

static PyObject *py_hyper_vectors(PyObject *self, PyObject *args)
{
    PyObject *o_rho, *o_wh, *o_om, *o_lam, *o_ab, *o_bv, *o_vy, *o_mk, *o_ck, *o_kk, *o_u, *o_sp;
    int L, m, p, nd;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOOiiii", &o_rho, &o_wh, &o_om, &o_lam, &o_ab, &o_bv, &o_vy, &o_mk, &o_ck,
                          &o_kk, &o_u, &o_sp, &L, &m, &p, &nd))
        return NULL;
    buffers b = {.n = 0};
    PyObject *ret = NULL;
    Py_buffer *rho, *wh, *om, *lam, *ab, *bv, *vy, *mk, *ck, *kk, *u, *sp;
    if (!check_dims(L, m, p, nd) || !(rho = acquire(&b, o_rho, COMPLEX, 0, "rho"))
        || !(wh = acquire(&b, o_wh, INDEX, 0, "where")) || !(om = acquire(&b, o_om, REAL, 0, "om"))
        || !(lam = acquire(&b, o_lam, COMPLEX, 0, "lam")) || !(ab = acquire(&b, o_ab, COMPLEX, 0, "ab"))
        || !(bv = acquire(&b, o_bv, COMPLEX, 0, "bvec")) || !(vy = acquire(&b, o_vy, COMPLEX, 0, "vy"))
        || !(mk = acquire(&b, o_mk, COMPLEX, 0, "mk")) || !(ck = acquire(&b, o_ck, COMPLEX, 0, "ck"))
        || !(kk = acquire(&b, o_kk, COMPLEX, 0, "kk")) || !(u = acquire(&b, o_u, COMPLEX, 1, "u"))
        || !(sp = acquire(&b, o_sp, REAL, 1, "spill")))
        goto done;
    Py_ssize_t nr = rho->len / rho->itemsize, ns = om->len / om->itemsize, nb = 2 * (Py_ssize_t)L + 1;
    if (!(sized(wh, nr, "where") && sized(lam, product(ns, m, 1, 1), "lam") && sized(ab, product(ns, m, p, p), "ab")
          && sized(bv, product(ns, m, p, 1), "bvec") && sized(vy, product(ns, m, nd, 1), "vy")
          && sized(mk, product(ns, p, p, 1), "mk") && sized(ck, product(ns, p, p, 1), "ck")
          && sized(kk, product(ns, p, p, 1), "kk") && sized(u, product(nr, nb, 2, nd), "u")
          && sized(sp, nr, "spill") && check_index(wh, nr, ns)))
        goto done;
    cplx *ws = malloc(sizeof(cplx) * hyper_vector_ws(L, p, nd));
    if (!ws) {
        PyErr_NoMemory();
        goto done;
    }
    const cplx *r = rho->buf, *lm = lam->buf, *a = ab->buf, *bb = bv->buf, *v = vy->buf, *m1 = mk->buf,
               *c1 = ck->buf, *k1 = kk->buf;
    const double *o = om->buf;
    const long long *w = wh->buf;
    cplx *uo = u->buf;
    double *so = sp->buf;
    size_t mpp = (size_t)m * p * p, pp = (size_t)p * p, mp = (size_t)m * p, mnd = (size_t)m * nd,
           unb = (size_t)nb * 2 * nd;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < nr; i++) {
        size_t j = (size_t)w[i];
        so[i] = hyper_vector_one(r[i], o[j], lm + j * m, a + j * mpp, bb + j * mp, v + j * mnd, m1 + j * pp,
                                 c1 + j * pp, k1 + j * pp, L, m, p, nd, uo + (size_t)i * unb, ws);
    }
    Py_END_ALLOW_THREADS
    free(ws);
    ret = Py_None;
    Py_INCREF(ret);
done:
    release(&b);
    return ret;
}

static PyMethodDef methods[] = {
    {"log_derivative", py_log_derivative, METH_VARARGS,
     "log_derivative(rho, where, om, lam, ab, mk, ck, kk, out, L, m, p): d/drho log det of the pole-free S per root"},
    {"hyper_vectors", py_hyper_vectors, METH_VARARGS,
     "hyper_vectors(rho, where, om, lam, ab, bvec, vy, mk, ck, kk, u, spill, L, m, p, nd): unit hyper-vectors and "
     "spill"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rotorstab_hill",
                                    "Compiled per-root kernels of linear_models.hill_tracking (see the C source).",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__rotorstab_hill(void)
{
    PyObject *mod = PyModule_Create(&module);
    if (mod && PyModule_AddIntConstant(mod, "ABI", KERNEL_ABI) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
