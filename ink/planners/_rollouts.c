/* BWTS's strategic rollouts (ink/planners/rollouts.py's `simulate`) compiled: the same rules, one
 * agent (strategy x world) at a time instead of numpy over all of them. rollouts.py keeps the
 * numpy version as the reference; tests check both give the same costs and actions. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const int DX[4] = {0, 1, 0, -1}, DY[4] = {1, 0, -1, 0};  /* up, right, down, left */

/* simulate(padded: uint8[n, (h+2)*(w+2)], h, w, sx, sy, gx, gy, targets: int64[n_t, 2],
 *          heads_for_goal: uint8[n_t], sweeps: int64[n_sw] (0 left, 1 right), max_steps, record)
 * -> (cost: bytes of float64[n_s * n], actions: bytes of int8[n_s * n * max_steps] or None) */
static PyObject *simulate(PyObject *self, PyObject *args) {
    PyObject *padded_obj, *targets_obj, *heads_obj, *sweeps_obj;
    int h, w, sx, sy, gx, gy, max_steps, record;
    if (!PyArg_ParseTuple(args, "OiiiiiiOOOip", &padded_obj, &h, &w, &sx, &sy, &gx, &gy, &targets_obj, &heads_obj,
                          &sweeps_obj, &max_steps, &record))
        return NULL;
    Py_buffer bp, bt, bh, bs;
    if (PyObject_GetBuffer(padded_obj, &bp, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (PyObject_GetBuffer(targets_obj, &bt, PyBUF_C_CONTIGUOUS) < 0) { PyBuffer_Release(&bp); return NULL; }
    if (PyObject_GetBuffer(heads_obj, &bh, PyBUF_C_CONTIGUOUS) < 0) { PyBuffer_Release(&bp); PyBuffer_Release(&bt); return NULL; }
    if (PyObject_GetBuffer(sweeps_obj, &bs, PyBUF_C_CONTIGUOUS) < 0) {
        PyBuffer_Release(&bp); PyBuffer_Release(&bt); PyBuffer_Release(&bh); return NULL;
    }
    const int W2 = w + 2, ncell = (h + 2) * (w + 2);
    const int n = (int)(bp.len / ncell), n_t = (int)(bt.len / 16), n_sw = (int)(bs.len / 8);
    const int n_s = n_t * n_sw;
    const long long B = (long long)n_s * n;
    const uint8_t *padded = (const uint8_t *)bp.buf;
    const int64_t *targets = (const int64_t *)bt.buf, *sweeps = (const int64_t *)bs.buf;
    const uint8_t *heads = (const uint8_t *)bh.buf;
    const int offset[4] = {W2, 1, -W2, -1};
    const int patience = 2 * (h + w);
    PyObject *cost_obj = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(B * sizeof(double)));
    PyObject *act_obj = record ? PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(B * max_steps)) : (Py_INCREF(Py_None), Py_None);
    uint8_t *known = (uint8_t *)malloc(ncell);
    uint8_t *border = (uint8_t *)calloc(ncell, 1);
    if (!cost_obj || !act_obj || !known || !border) {
        Py_XDECREF(cost_obj); Py_XDECREF(act_obj); free(known); free(border);
        PyBuffer_Release(&bp); PyBuffer_Release(&bt); PyBuffer_Release(&bh); PyBuffer_Release(&bs);
        return PyErr_NoMemory();
    }
    for (int y = 0; y < h + 2; y++)
        for (int x = 0; x < W2; x++)
            border[y * W2 + x] = (y == 0 || x == 0 || y == h + 1 || x == w + 1);
    double *cost = (double *)PyBytes_AS_STRING(cost_obj);
    int8_t *actions = record ? (int8_t *)PyBytes_AS_STRING(act_obj) : NULL;
    if (actions) memset(actions, -1, (size_t)(B * max_steps));
    Py_BEGIN_ALLOW_THREADS
    for (long long b = 0; b < B; b++) {
        const int s = (int)(b / n), world = (int)(b % n);
        const int t_i = s / n_sw, sweep = (int)sweeps[s % n_sw];
        const int tx0 = (int)targets[2 * t_i], ty0 = (int)targets[2 * t_i + 1];
        const uint8_t *wall = padded + (size_t)world * ncell;
        int8_t *act = actions ? actions + b * max_steps : NULL;
        memcpy(known, border, ncell);
        int x = sx, y = sy, phase = heads[t_i], sweeping = 0, primary = 0, sdir = 0, quiet = 0;
        double c = 0.0;
        int done = 0, looping = 0;
        for (int t = 0; t < max_steps; t++) {
            const int at_goal = x == gx && y == gy;
            if (quiet > patience) looping = 1;  /* as the numpy version: circling, even on arrival */
            if (at_goal || looping) { done = at_goal; break; }
            if (!phase && x == tx0 && y == ty0) phase = 1;  /* at its border midpoint: now the goal */
            const int tx = phase ? gx : tx0, ty = phase ? gy : ty0;
            const int here = (y + 1) * W2 + x + 1;
            const int vdir = ty > y ? 0 : 2, hdir = tx > x ? 1 : 3;
            const int has_v = ty != y, has_h = tx != x;
            const int first = sweep == 0 ? vdir : hdir, second = sweep == 0 ? hdir : vdir;
            const int has_first = sweep == 0 ? has_v : has_h, has_second = sweep == 0 ? has_h : has_v;
            const int ok_first = has_first && !known[here + offset[first]];
            const int ok_second = has_second && !known[here + offset[second]];
            int move = ok_first ? first : second;
            if (!(ok_first || ok_second) && !sweeping) {  /* start sweeping along the wall */
                const int p = has_first ? first : second;
                primary = p;
                sdir = (p == 0 || p == 2) ? (sweep == 0 ? 3 : 1) : (sweep == 0 ? 0 : 2);
                sweeping = 1;
            }
            if (sweeping) {  /* keep trying the blocked primary direction, else walk along the wall */
                const int p_free = !known[here + offset[primary]];
                if (!p_free && known[here + offset[sdir]]) sdir = (sdir + 2) % 4;
                move = p_free ? primary : sdir;
            }
            if (act) act[t] = (int8_t)move;
            const int nx = x + DX[move], ny = y + DY[move];
            const int cell = (ny + 1) * W2 + nx + 1;
            const int hit = wall[cell];
            c += 1.0;
            quiet += 1;
            if (hit) {
                if (!known[cell]) quiet = 0;
                known[cell] = 1;
            } else {
                if (sweeping && move == primary) sweeping = 0;  /* past the wall */
                x = nx;
                y = ny;
            }
        }
        cost[b] = (done && !looping) ? c : (double)max_steps;
    }
    Py_END_ALLOW_THREADS
    free(known);
    free(border);
    PyBuffer_Release(&bp); PyBuffer_Release(&bt); PyBuffer_Release(&bh); PyBuffer_Release(&bs);
    return Py_BuildValue("NN", cost_obj, act_obj);
}

static PyMethodDef methods[] = {
    {"simulate", simulate, METH_VARARGS, "BWTS's strategic rollouts (see ink/planners/rollouts.py)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rollouts", NULL, -1, methods};

PyMODINIT_FUNC PyInit__rollouts(void) { return PyModule_Create(&module); }
