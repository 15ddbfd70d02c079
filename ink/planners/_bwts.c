/* BWTS's tree search (ink/planners/bwts.py's BWTS.search) compiled: the same four stages, the same
 * selection rules, cycle rule, leaves and backpropagation, on a tree kept in flat arrays. Belief
 * subsets are bitsets of `nwords` 64-bit words (world i is bit i). bwts.py keeps the Python search
 * as the reference; the two draw different random numbers, so tests compare what does not depend
 * on them: the value of a complete tree (an optimum) and the policies' mean costs.
 *
 * Python sees a Tree object: new_node / search / info / children / mask / clone, and node ids. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int32_t cell, size, visits, open, n_children, n_untried;
    int8_t untried[4], complete;
    double mass;         /* the worlds' prior weight (their number when uniform) */
    double rollout, q;
    int32_t children[4]; /* chance node ids */
    int64_t mask;        /* offset of its bitset in Tree.masks (shared by clones: never mutated) */
} DNode;

typedef struct {
    int32_t action, visits, minus, plus; /* minus = (v, W-) after a bump, plus = (v^a, W+); -1: none */
    double q;
    int8_t complete;
} CNode;

typedef struct {
    PyObject_HEAD
    int n, nwords, ncells, goal, sample, n_strat;
    double c_e;
    uint64_t *wall_bits; /* [ncells][nwords]: the worlds with a wall at each cell */
    double *dist;        /* [n][ncells]: goal distance in each world */
    double *weight;      /* [n]: the worlds' prior weights (mean 1), or NULL: uniform */
    int32_t *succ;       /* [ncells][4]: successor per action, -1 off the grid */
    PyObject *costs_fn;  /* costs_fn(cell) -> float64[n_strat, n] (RolloutTable.costs) */
    Py_buffer *costs;    /* [ncells], filled on first use */
    char *have_costs;
    DNode *d; int64_t nd, cap_d;
    CNode *c; int64_t nc, cap_c;
    uint64_t *masks; int64_t nm, cap_m;
    int64_t *path_u, *path_c, cap_path;
    uint64_t rng;
    int64_t nodes; /* expansions that created children (SearchStats.nodes) */
} Tree;

/* -- helpers ------------------------------------------------------------------------------ */
static uint64_t next_u64(Tree *t) { /* splitmix64 */
    uint64_t z = (t->rng += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
static double next_double(Tree *t) { return (double)(next_u64(t) >> 11) * 0x1.0p-53; }

static int grow(void **buf, int64_t *cap, int64_t need, size_t item) {
    if (need <= *cap) return 0;
    int64_t c = *cap ? *cap : 1024;
    while (c < need) c *= 2;
    void *p = realloc(*buf, (size_t)c * item);
    if (!p) { PyErr_NoMemory(); return -1; }
    *buf = p; *cap = c;
    return 0;
}

static int popcount_words(const uint64_t *m, int nw) {
    int s = 0;
    for (int i = 0; i < nw; i++) s += __builtin_popcountll(m[i]);
    return s;
}

static const double *costs_of(Tree *t, int cell) {
    if (!t->have_costs[cell]) {
        PyObject *arr = PyObject_CallFunction(t->costs_fn, "i", cell);
        if (!arr) return NULL;
        if (PyObject_GetBuffer(arr, &t->costs[cell], PyBUF_C_CONTIGUOUS) < 0) { Py_DECREF(arr); return NULL; }
        Py_DECREF(arr); /* the buffer holds its own reference */
        if (t->costs[cell].len != (Py_ssize_t)t->n_strat * t->n * (Py_ssize_t)sizeof(double)) {
            PyBuffer_Release(&t->costs[cell]);
            PyErr_SetString(PyExc_ValueError, "costs_fn must return float64[n_strategies, n_worlds]");
            return NULL;
        }
        t->have_costs[cell] = 1;
    }
    return (const double *)t->costs[cell].buf;
}

/* A new decision node (cell, mask at offset m); -1 on error. Leaves: the goal (0) and one world
 * (its shortest path); else the rollout value, Eq. 4: min over strategies of the mean cost. */
static int64_t new_dnode(Tree *t, int cell, int64_t m) {
    if (grow((void **)&t->d, &t->cap_d, t->nd + 1, sizeof(DNode)) < 0) return -1;
    const uint64_t *mask = t->masks + m;
    DNode u;
    memset(&u, 0, sizeof u);
    u.cell = cell; u.mask = m; u.size = popcount_words(mask, t->nwords);
    u.mass = u.size;
    if (t->weight) {
        u.mass = 0.0;
        for (int i = 0; i < t->nwords; i++)
            for (uint64_t b = mask[i]; b; b &= b - 1) u.mass += t->weight[i * 64 + __builtin_ctzll(b)];
    }
    if (cell == t->goal) {
        u.rollout = 0.0; u.complete = 1;
    } else if (u.size == 1) {
        int w = 0;
        for (int i = 0; i < t->nwords; i++)
            if (mask[i]) { w = i * 64 + __builtin_ctzll(mask[i]); break; }
        u.rollout = t->dist[(int64_t)w * t->ncells + cell]; u.complete = 1;
    } else {
        const double *cost = costs_of(t, cell);
        if (!cost) return -1;
        double best = INFINITY;
        for (int s = 0; s < t->n_strat; s++) {
            const double *row = cost + (int64_t)s * t->n;
            double sum = 0.0;
            if (t->weight) { /* the prior-weighted mean */
                for (int i = 0; i < t->nwords; i++)
                    for (uint64_t b = mask[i]; b; b &= b - 1) {
                        const int w = i * 64 + __builtin_ctzll(b);
                        sum += row[w] * t->weight[w];
                    }
            } else {
                for (int i = 0; i < t->nwords; i++)
                    for (uint64_t b = mask[i]; b; b &= b - 1) sum += row[i * 64 + __builtin_ctzll(b)];
            }
            const double mean = sum / u.mass;
            if (mean < best) best = mean;
        }
        u.rollout = best;
        u.n_untried = 4;
        for (int a = 0; a < 4; a++) u.untried[a] = (int8_t)a;
    }
    u.q = u.rollout;
    t->d[t->nd] = u;
    return t->nd++;
}

static int64_t new_cnode(Tree *t, int action, int64_t minus, int64_t plus, double q, int complete) {
    if (grow((void **)&t->c, &t->cap_c, t->nc + 1, sizeof(CNode)) < 0) return -1;
    CNode *ch = &t->c[t->nc];
    ch->action = action; ch->visits = 0; ch->minus = (int32_t)minus; ch->plus = (int32_t)plus;
    ch->q = q; ch->complete = (int8_t)complete;
    return t->nc++;
}

/* chance Q = mass-weighted mean of its children's Q; complete when they all are */
static void update_chance(Tree *t, CNode *ch, double mass) {
    double q = 0.0;
    int complete = 1;
    if (ch->minus >= 0) { q += t->d[ch->minus].mass * t->d[ch->minus].q; complete &= t->d[ch->minus].complete; }
    if (ch->plus >= 0) { q += t->d[ch->plus].mass * t->d[ch->plus].q; complete &= t->d[ch->plus].complete; }
    ch->q = q / mass;
    ch->complete = (int8_t)complete;
}

static int on_path(Tree *t, int64_t depth, int cell, const uint64_t *mask) {
    for (int64_t i = 0; i < depth; i++) {
        const DNode *u = &t->d[t->path_u[i]];
        if (u->cell == cell && !memcmp(t->masks + u->mask, mask, (size_t)t->nwords * 8)) return 1;
    }
    return 0;
}

/* Expansion of action a at node ui (path_u[0..depth) holds the path, ui included); -1 on error. */
static int64_t expand(Tree *t, int64_t ui, int a, int64_t depth) {
    const int nw = t->nwords, cell = t->d[ui].cell, target = t->succ[cell * 4 + a];
    if (target < 0) return new_cnode(t, a, -1, -1, INFINITY, 1); /* off the grid: a bump to itself */
    if (grow((void **)&t->masks, &t->cap_m, t->nm + 2 * nw, sizeof(uint64_t)) < 0) return -1;
    const int64_t wm = t->nm, fm = t->nm + nw;
    const uint64_t *um = t->masks + t->d[ui].mask, *wb = t->wall_bits + (int64_t)target * nw;
    uint64_t *wall = t->masks + wm, *free_ = t->masks + fm;
    int any_wall = 0, any_free = 0, all_wall = 1;
    for (int i = 0; i < nw; i++) {
        wall[i] = um[i] & wb[i]; free_[i] = um[i] & ~wb[i];
        any_wall |= wall[i] != 0; any_free |= free_[i] != 0; all_wall &= wall[i] == um[i];
    }
    if ((any_wall && on_path(t, depth, cell, wall)) || (any_free && on_path(t, depth, target, free_)) || all_wall)
        return new_cnode(t, a, -1, -1, INFINITY, 1); /* a cycle: never optimal */
    t->nodes++;
    int64_t minus = -1, plus = -1;
    if (any_wall) t->nm += nw;
    if (any_free) {
        if (!any_wall) memmove(t->masks + wm, t->masks + fm, (size_t)nw * 8);
        t->nm += nw;
    }
    if (any_wall && (minus = new_dnode(t, cell, wm)) < 0) return -1;
    if (any_free && (plus = new_dnode(t, target, any_wall ? fm : wm)) < 0) return -1;
    const int64_t ci = new_cnode(t, a, minus, plus, 0.0, 0);
    if (ci < 0) return -1;
    update_chance(t, &t->c[ci], t->d[ui].mass);
    return ci;
}

static void backpropagate(Tree *t, int64_t depth) {
    for (int64_t k = depth - 1; k >= 0; k--) {
        DNode *u = &t->d[t->path_u[k]];
        if (t->path_c[k] >= 0) {
            CNode *ch = &t->c[t->path_c[k]];
            if (ch->q != INFINITY) {
                const int was = ch->complete;
                update_chance(t, ch, u->mass);
                if (ch->complete && !was) u->open--;
            }
        }
        const int done = !u->n_untried && !u->open;
        double best = done ? INFINITY : u->rollout; /* an unfinished node may still follow its strategy */
        for (int i = 0; i < u->n_children; i++) {
            const double v = 1.0 + t->c[u->children[i]].q;
            if (v < best) best = v;
        }
        u->q = best;
        if (done) u->complete = 1;
    }
}

static int path_room(Tree *t, int64_t need) {
    if (need <= t->cap_path) return 0;
    int64_t c = t->cap_path ? t->cap_path : 256;
    while (c < need) c *= 2;
    int64_t *pu = realloc(t->path_u, (size_t)c * 8), *pc;
    if (!pu) { PyErr_NoMemory(); return -1; }
    t->path_u = pu;
    pc = realloc(t->path_c, (size_t)c * 8);
    if (!pc) { PyErr_NoMemory(); return -1; }
    t->path_c = pc; t->cap_path = c;
    return 0;
}

/* One iteration from root: selection -> expansion -> backpropagation. -1 on error. */
static int iterate(Tree *t, int64_t root) {
    int64_t depth = 0, ui = root;
    const double c_e = t->c_e;
    for (;;) {
        if (path_room(t, depth + 1) < 0) return -1;
        DNode *u = &t->d[ui];
        u->visits++;
        t->path_u[depth] = ui;
        if (u->n_untried) break;
        int64_t best = -1;
        double best_score = INFINITY;
        const double log_n = log((double)u->visits);
        for (int i = 0; i < u->n_children; i++) {
            const CNode *c = &t->c[u->children[i]];
            if (c->complete) continue;
            const double score = c->q - c_e * sqrt(log_n / c->visits);
            if (score < best_score) { best = u->children[i]; best_score = score; }
        }
        if (best < 0) { /* every action is solved: this node is complete */
            u->complete = 1;
            t->path_c[depth++] = -1;
            backpropagate(t, depth);
            return 0;
        }
        CNode *ch = &t->c[best];
        ch->visits++;
        t->path_c[depth++] = best;
        const int32_t m = ch->minus, p = ch->plus;
        if (m < 0 || t->d[m].complete) ui = p;
        else if (p < 0 || t->d[p].complete) ui = m;
        else if (t->sample) {
            const double ms = t->d[m].mass, ps = t->d[p].mass;
            ui = next_double(t) * (ms + ps) < ms ? m : p;
        } else { /* deterministic: argmin N(child) |W \ child| (masses: exact integers when uniform) */
            ui = (double)t->d[m].visits * t->d[p].mass <= (double)t->d[p].visits * t->d[m].mass ? m : p;
        }
    }
    /* expansion of one random untried action */
    DNode *u = &t->d[ui];
    const int k = (int)(next_u64(t) % (uint64_t)u->n_untried);
    const int a = u->untried[k];
    for (int i = k; i + 1 < u->n_untried; i++) u->untried[i] = u->untried[i + 1];
    u->n_untried--;
    const int64_t ci = expand(t, ui, a, depth + 1);
    if (ci < 0) return -1;
    u = &t->d[ui]; /* expand may have moved the arrays */
    u->children[u->n_children++] = (int32_t)ci;
    if (!t->c[ci].complete) u->open++;
    t->c[ci].visits++;
    t->path_c[depth++] = ci;
    backpropagate(t, depth);
    return 0;
}

/* A deep copy of node ui's subtree (bitsets shared); -1 on error. */
static int64_t clone_node(Tree *t, int64_t ui) {
    if (grow((void **)&t->d, &t->cap_d, t->nd + 1, sizeof(DNode)) < 0) return -1;
    const int64_t vi = t->nd++;
    t->d[vi] = t->d[ui];
    for (int i = 0; i < t->d[ui].n_children; i++) {
        const CNode src = t->c[t->d[ui].children[i]];
        int64_t m = -1, p = -1;
        if (src.minus >= 0 && (m = clone_node(t, src.minus)) < 0) return -1;
        if (src.plus >= 0 && (p = clone_node(t, src.plus)) < 0) return -1;
        const int64_t ci = new_cnode(t, src.action, m, p, src.q, src.complete);
        if (ci < 0) return -1;
        t->c[ci].visits = src.visits;
        t->d[vi].children[i] = (int32_t)ci;
    }
    return vi;
}

/* -- the Python type ---------------------------------------------------------------------- */
static int check_id(Tree *t, long long id) {
    if (id < 0 || id >= t->nd) { PyErr_SetString(PyExc_IndexError, "no such node"); return -1; }
    return 0;
}

static int copy_buffer(PyObject *obj, void **dst, Py_ssize_t len, const char *what) {
    Py_buffer b;
    if (PyObject_GetBuffer(obj, &b, PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (b.len != len) {
        PyBuffer_Release(&b);
        PyErr_Format(PyExc_ValueError, "%s: expected %zd bytes", what, len);
        return -1;
    }
    *dst = malloc((size_t)len ? (size_t)len : 1);
    if (!*dst) { PyBuffer_Release(&b); PyErr_NoMemory(); return -1; }
    memcpy(*dst, b.buf, (size_t)len);
    PyBuffer_Release(&b);
    return 0;
}

/* Tree(n, ncells, goal, c_e, sample, n_strategies, wall_bits: uint64[ncells, nwords],
 *      dist: float64[n, ncells], succ: int32[ncells, 4], costs_fn[, weights: float64[n] or None]) */
static int Tree_init(Tree *t, PyObject *args, PyObject *kw) {
    PyObject *wb, *dist, *succ, *fn, *weights = Py_None;
    int sample;
    if (t->costs_fn) { PyErr_SetString(PyExc_RuntimeError, "Tree is already initialised"); return -1; }
    if (!PyArg_ParseTuple(args, "iiidpiOOOO|O", &t->n, &t->ncells, &t->goal, &t->c_e, &sample, &t->n_strat,
                          &wb, &dist, &succ, &fn, &weights))
        return -1;
    if (t->n < 1 || t->ncells < 1 || t->n_strat < 1) { PyErr_SetString(PyExc_ValueError, "empty tree"); return -1; }
    t->sample = sample;
    t->nwords = (t->n + 63) / 64;
    if (copy_buffer(wb, (void **)&t->wall_bits, (Py_ssize_t)t->ncells * t->nwords * 8, "wall_bits") < 0) return -1;
    if (copy_buffer(dist, (void **)&t->dist, (Py_ssize_t)t->n * t->ncells * 8, "dist") < 0) return -1;
    if (copy_buffer(succ, (void **)&t->succ, (Py_ssize_t)t->ncells * 4 * 4, "succ") < 0) return -1;
    if (weights != Py_None && copy_buffer(weights, (void **)&t->weight, (Py_ssize_t)t->n * 8, "weights") < 0) return -1;
    t->costs = calloc((size_t)t->ncells, sizeof(Py_buffer));
    t->have_costs = calloc((size_t)t->ncells, 1);
    if (!t->costs || !t->have_costs) { PyErr_NoMemory(); return -1; }
    Py_INCREF(fn);
    t->costs_fn = fn;
    return 0;
}

static void Tree_dealloc(Tree *t) {
    if (t->costs && t->have_costs)
        for (int i = 0; i < t->ncells; i++)
            if (t->have_costs[i]) PyBuffer_Release(&t->costs[i]);
    free(t->costs); free(t->have_costs);
    Py_XDECREF(t->costs_fn);
    free(t->wall_bits); free(t->dist); free(t->succ); free(t->weight);
    free(t->d); free(t->c); free(t->masks); free(t->path_u); free(t->path_c);
    Py_TYPE(t)->tp_free((PyObject *)t);
}

/* new_node(cell, mask: bytes of nwords little-endian words) -> id */
static PyObject *Tree_new_node(Tree *t, PyObject *args) {
    int cell;
    Py_buffer b;
    if (!PyArg_ParseTuple(args, "iy*", &cell, &b)) return NULL;
    if (b.len != (Py_ssize_t)t->nwords * 8 || cell < 0 || cell >= t->ncells) {
        PyBuffer_Release(&b);
        PyErr_SetString(PyExc_ValueError, "new_node: bad cell or mask length");
        return NULL;
    }
    if (grow((void **)&t->masks, &t->cap_m, t->nm + t->nwords, sizeof(uint64_t)) < 0) { PyBuffer_Release(&b); return NULL; }
    memcpy(t->masks + t->nm, b.buf, (size_t)b.len);
    PyBuffer_Release(&b);
    const int64_t m = t->nm;
    t->nm += t->nwords;
    const int64_t id = new_dnode(t, cell, m);
    return id < 0 ? NULL : PyLong_FromLongLong(id);
}

/* search(id, iterations, seed) -> (iterations done, complete, nodes created) */
static PyObject *Tree_search(Tree *t, PyObject *args) {
    long long id, iterations;
    unsigned long long seed;
    if (!PyArg_ParseTuple(args, "LLK", &id, &iterations, &seed)) return NULL;
    if (check_id(t, id) < 0) return NULL;
    t->rng = seed;
    const int64_t nodes0 = t->nodes;
    long long done = 0;
    for (; done < iterations && !t->d[id].complete; done++)
        if (iterate(t, id) < 0) return NULL;
    return Py_BuildValue("LiL", done, (int)t->d[id].complete, (long long)(t->nodes - nodes0));
}

/* info(id) -> (cell, size, visits, rollout, q, complete) */
static PyObject *Tree_info(Tree *t, PyObject *args) {
    long long id;
    if (!PyArg_ParseTuple(args, "L", &id) || check_id(t, id) < 0) return NULL;
    const DNode *u = &t->d[id];
    return Py_BuildValue("iiiddO", u->cell, u->size, u->visits, u->rollout, u->q, u->complete ? Py_True : Py_False);
}

/* children(id) -> ((action, q, complete, visits, minus id or -1, plus id or -1), ...) */
static PyObject *Tree_children(Tree *t, PyObject *args) {
    long long id;
    if (!PyArg_ParseTuple(args, "L", &id) || check_id(t, id) < 0) return NULL;
    const DNode *u = &t->d[id];
    PyObject *out = PyTuple_New(u->n_children);
    if (!out) return NULL;
    for (int i = 0; i < u->n_children; i++) {
        const CNode *c = &t->c[u->children[i]];
        PyObject *item = Py_BuildValue("idOiii", c->action, c->q, c->complete ? Py_True : Py_False, c->visits,
                                       c->minus, c->plus);
        if (!item) { Py_DECREF(out); return NULL; }
        PyTuple_SET_ITEM(out, i, item);
    }
    return out;
}

static PyObject *Tree_mask(Tree *t, PyObject *args) {
    long long id;
    if (!PyArg_ParseTuple(args, "L", &id) || check_id(t, id) < 0) return NULL;
    return PyBytes_FromStringAndSize((const char *)(t->masks + t->d[id].mask), (Py_ssize_t)t->nwords * 8);
}

static PyObject *Tree_clone(Tree *t, PyObject *args) {
    long long id;
    if (!PyArg_ParseTuple(args, "L", &id) || check_id(t, id) < 0) return NULL;
    const int64_t v = clone_node(t, id);
    return v < 0 ? NULL : PyLong_FromLongLong(v);
}

static PyMethodDef Tree_methods[] = {
    {"new_node", (PyCFunction)Tree_new_node, METH_VARARGS, "new_node(cell, mask_bytes) -> id"},
    {"search", (PyCFunction)Tree_search, METH_VARARGS, "search(id, iterations, seed) -> (iterations, complete, nodes)"},
    {"info", (PyCFunction)Tree_info, METH_VARARGS, "info(id) -> (cell, size, visits, rollout, q, complete)"},
    {"children", (PyCFunction)Tree_children, METH_VARARGS,
     "children(id) -> ((action, q, complete, visits, minus, plus), ...)"},
    {"mask", (PyCFunction)Tree_mask, METH_VARARGS, "mask(id) -> bytes"},
    {"clone", (PyCFunction)Tree_clone, METH_VARARGS, "clone(id) -> id of a deep copy of its subtree"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject TreeType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "ink.planners._bwts.Tree",
    .tp_basicsize = sizeof(Tree),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A BWTS search tree in flat arrays (see ink/planners/bwts.py)",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Tree_init,
    .tp_dealloc = (destructor)Tree_dealloc,
    .tp_methods = Tree_methods,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_bwts", "BWTS's tree search, compiled.", -1, NULL};

PyMODINIT_FUNC PyInit__bwts(void) {
    if (PyType_Ready(&TreeType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&TreeType);
    if (PyModule_AddObject(m, "Tree", (PyObject *)&TreeType) < 0) { Py_DECREF(&TreeType); Py_DECREF(m); return NULL; }
    return m;
}
