/* The exact solver's search (ink/planners/exact.py) compiled: C*(cell, belief) by AND-OR
 * branch and bound over (cell, set of worlds), the same decisions as the Python search
 * (walk over certainly-free cells to u, probe an uncertain neighbour c of u), with three
 * additions that keep it exact:
 *
 *  - threshold search: solve(v, S, cap) returns the exact value when it is below cap and
 *    otherwise a lower bound >= cap, so a probe is refuted as soon as one outcome is proved
 *    too dear; the memo keeps lower bounds from refuted searches and exact values;
 *  - symmetry: when the belief set is closed under the diagonal transpose and the goal lies on
 *    the diagonal, (v, S) and its transpose share one memo entry;
 *  - worlds as bitsets (up to 256) and per-cell tables, so a bound costs a few popcounts;
 *  - where a belief mixes line groups, the groups' own optima as the bound (see `bound`).
 *
 * The Python search stays the reference (tests compare both on small sets).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#define MAXW 4              /* 64-bit words per world set: up to 256 worlds */
#define MAXC 256            /* cells */
#define EPS 1e-9

typedef struct { uint64_t b[MAXW]; } set_t;

typedef struct {
    set_t key;
    int16_t v;              /* -1: empty slot */
    uint8_t exact;          /* value is exact (else a lower bound) */
    int16_t u, c;           /* the choice of an exact entry: walk to u, probe c (-1, -1: walk to the goal) */
    double value;
} entry_t;

typedef struct { double lb; int16_t u, c; } probe_t;

typedef struct {
    PyObject_HEAD
    int n, h, w, ncell, goal, nwords, ngroups;
    set_t wallmask[MAXC];   /* worlds with a wall at each cell */
    int32_t *dist;          /* dist[c * n + world]: moves to the goal in that world */
    set_t *groupmask;       /* worlds of each line group */
    uint8_t *cross;         /* cross[g * ncell + c]: the closed line of group g cuts c off the goal */
    int16_t *perm;          /* the transposed world of each world, or NULL */
    int16_t tcell[MAXC];    /* the transposed cell */
    int16_t succ[MAXC][4];
    entry_t *table;
    size_t cap, used;
    long long nodes, budget;
    PyObject *progress;     /* called every 2^10 nodes with (nodes, memo entries), or NULL */
    int failed;             /* 1: node budget exceeded, 2: a Python exception (e.g. Ctrl-C) */
    int plain;              /* 1: no thresholds (children solved exactly, as the Python search does): for measuring */
    int16_t *gworlds;       /* gworlds[g * gmax + i]: the i-th world of group g */
    int *gsize, gmax;       /* worlds per group, their maximum */
    double *gvalue;         /* gvalue[(g * ncell + v) << gmax | local mask]: C* of that group's sub-belief, or NAN */
    double *weight;         /* [n]: the worlds' prior weights (all > 0), or NULL: uniform (the counts) */
} Solver;

/* -- sets ---------------------------------------------------------------------------------- */

static inline int set_count(const Solver *s, const set_t *a) {
    int k = 0;
    for (int i = 0; i < s->nwords; i++) k += __builtin_popcountll(a->b[i]);
    return k;
}

/* a set's prior mass: its number of worlds when uniform, else the sum of their weights */
static inline double set_mass(const Solver *s, const set_t *a) {
    if (!s->weight) return (double)set_count(s, a);
    double m = 0.0;
    for (int i = 0; i < s->nwords; i++)
        for (uint64_t bits = a->b[i]; bits; bits &= bits - 1) m += s->weight[i * 64 + __builtin_ctzll(bits)];
    return m;
}

static int cmp_desc(const void *pa, const void *pb) {
    const double a = *(const double *)pa, b = *(const double *)pb;
    return a < b ? 1 : a > b ? -1 : 0;
}

static inline void set_and(const Solver *s, set_t *out, const set_t *a, const set_t *b) {
    for (int i = 0; i < s->nwords; i++) out->b[i] = a->b[i] & b->b[i];
}

static inline void set_andnot(const Solver *s, set_t *out, const set_t *a, const set_t *b) {
    for (int i = 0; i < s->nwords; i++) out->b[i] = a->b[i] & ~b->b[i];
}

static inline int set_cmp(const Solver *s, const set_t *a, const set_t *b) {
    for (int i = s->nwords - 1; i >= 0; i--) {
        if (a->b[i] != b->b[i]) return a->b[i] < b->b[i] ? -1 : 1;
    }
    return 0;
}

static inline int first_world(const Solver *s, const set_t *a) {
    for (int i = 0; i < s->nwords; i++)
        if (a->b[i]) return i * 64 + __builtin_ctzll(a->b[i]);
    return -1;
}

/* -- the memo: open addressing, linear probing --------------------------------------------- */

static inline uint64_t hash_key(const Solver *s, int v, const set_t *a) {
    uint64_t x = (uint64_t)v * 0x9E3779B97F4A7C15ull;
    for (int i = 0; i < s->nwords; i++) {
        x ^= a->b[i] + 0x9E3779B97F4A7C15ull + (x << 6) + (x >> 2);
        x *= 0xBF58476D1CE4E5B9ull;
    }
    return x ^ (x >> 31);
}

static entry_t *lookup(Solver *s, int v, const set_t *a, int insert);

static int grow(Solver *s) {
    entry_t *old = s->table;
    size_t old_cap = s->cap;
    size_t cap = old_cap ? old_cap * 2 : (1u << 16);
    entry_t *t = (entry_t *)malloc(cap * sizeof(entry_t));
    if (!t) return -1;
    for (size_t i = 0; i < cap; i++) t[i].v = -1;
    s->table = t;
    s->cap = cap;
    s->used = 0;
    for (size_t i = 0; i < old_cap; i++) {
        if (old[i].v < 0) continue;
        entry_t *e = lookup(s, old[i].v, &old[i].key, 1);
        *e = old[i];
    }
    free(old);
    return 0;
}

/* The entry of (v, a); with insert, a fresh one (v set, value -inf) when absent; NULL on no memory. */
static entry_t *lookup(Solver *s, int v, const set_t *a, int insert) {
    if (insert && (s->used + 1) * 10 > s->cap * 7) {
        if (grow(s) < 0) return NULL;
    }
    if (!s->cap) return NULL;
    size_t mask = s->cap - 1, i = hash_key(s, v, a) & mask;
    for (;;) {
        entry_t *e = &s->table[i];
        if (e->v < 0) {
            if (!insert) return NULL;
            e->v = (int16_t)v;
            e->key = *a;
            e->exact = 0;
            e->u = e->c = -1;
            e->value = -INFINITY;
            s->used++;
            return e;
        }
        if (e->v == v && set_cmp(s, &e->key, a) == 0) return e;
        i = (i + 1) & mask;
    }
}

/* -- the bound ----------------------------------------------------------------------------- */

/* h(v, S): mean shortest distance over the worlds plus, per line group the agent must cross,
 * the k (k - 1) / 2 bumps its k remaining candidate openings cost at least (exact.py's docstring);
 * weighted, the means are the prior's and the j-th opening probed (from 0) costs j bumps in its
 * world, least in expectation when the heaviest are probed first. k: the set's mass. */
static double closed_bound(const Solver *s, int v, const set_t *a, double k) {
    const int32_t *d = s->dist + (size_t)v * s->n;
    double sum = 0.0;
    for (int i = 0; i < s->nwords; i++) {
        uint64_t bits = a->b[i];
        while (bits) {
            const int w = i * 64 + __builtin_ctzll(bits);
            sum += s->weight ? s->weight[w] * d[w] : d[w];
            bits &= bits - 1;
        }
    }
    for (int g = 0; g < s->ngroups; g++) {
        if (!s->cross[(size_t)g * s->ncell + v]) continue;
        set_t m;
        set_and(s, &m, a, &s->groupmask[g]);
        int kg = set_count(s, &m);
        if (!s->weight) { sum += 0.5 * kg * (kg - 1); continue; }
        if (kg < 2) continue;
        double ws[64 * MAXW];
        int j = 0;
        for (int i = 0; i < s->nwords; i++)
            for (uint64_t bits = m.b[i]; bits; bits &= bits - 1) ws[j++] = s->weight[i * 64 + __builtin_ctzll(bits)];
        qsort(ws, (size_t)kg, sizeof(double), cmp_desc);
        for (j = 1; j < kg; j++) sum += j * ws[j];
    }
    return sum / k;
}

static double solve(Solver *s, int v, const set_t *a, double cap);

/* With worlds from several groups, a tighter bound: being told the group can only help, so
 * C*(v, S) >= sum_g |S_g| / |S| C*(v, S_g), each group's own optimum solved exactly (once, cached);
 * it charges the walking back and forth along a line that the closed form leaves out. */
static double bound(Solver *s, int v, const set_t *a, double k) {
    if (!s->gvalue) return closed_bound(s, v, a, k);
    double sum = 0.0;
    int groups = 0;
    for (int g = 0; g < s->ngroups && groups < 2; g++) {
        set_t m;
        set_and(s, &m, a, &s->groupmask[g]);
        if (set_count(s, &m)) groups++;
    }
    if (groups < 2) return closed_bound(s, v, a, k);
    for (int g = 0; g < s->ngroups; g++) {
        set_t m;
        set_and(s, &m, a, &s->groupmask[g]);
        int kg = set_count(s, &m);
        if (!kg) continue;
        if (kg == 1) {
            const int w = first_world(s, &m);
            sum += (s->weight ? s->weight[w] : 1.0) * s->dist[(size_t)v * s->n + w];
            continue;
        }
        unsigned local = 0;
        for (int i = 0; i < s->gsize[g]; i++) {
            int w = s->gworlds[g * s->gmax + i];
            if (m.b[w >> 6] >> (w & 63) & 1) local |= 1u << i;
        }
        double *slot = &s->gvalue[(((size_t)g * s->ncell + v) << s->gmax) | local];
        if (isnan(*slot)) {
            double value = solve(s, v, &m, INFINITY);
            if (s->failed) return 0.0;  /* the caller stops on failed */
            *slot = value;
        }
        sum += (s->weight ? set_mass(s, &m) : kg) * *slot;
    }
    return sum / k;
}

/* -- symmetry ------------------------------------------------------------------------------ */

static int transposed(const Solver *s, int v, const set_t *a, int *tv, set_t *ta) {
    if (!s->perm) return 0;
    memset(ta, 0, sizeof(set_t));
    for (int i = 0; i < s->nwords; i++) {
        uint64_t bits = a->b[i];
        while (bits) {
            int w = s->perm[i * 64 + __builtin_ctzll(bits)];
            ta->b[w >> 6] |= 1ull << (w & 63);
            bits &= bits - 1;
        }
    }
    *tv = s->tcell[v];
    return *tv < v || (*tv == v && set_cmp(s, ta, a) < 0);  /* 1: the transpose is the canonical form */
}

/* -- search -------------------------------------------------------------------------------- */

static int cmp_probe(const void *pa, const void *pb) {
    const probe_t *a = (const probe_t *)pa, *b = (const probe_t *)pb;
    if (a->lb < b->lb) return -1;
    if (a->lb > b->lb) return 1;
    if (a->u != b->u) return a->u - b->u;
    return a->c - b->c;
}

/* Search (v, a) below cap; fills its memo entry (exact value and choice, or a lower bound >= cap). */
static double search(Solver *s, int v, const set_t *a, double cap) {
    int n = set_count(s, a), ncell = s->ncell;
    const double mass = set_mass(s, a);
    uint8_t freec[MAXC], unc[MAXC];
    int32_t d[MAXC];
    int16_t queue[MAXC];
    for (int c = 0; c < ncell; c++) {
        set_t m;
        set_and(s, &m, a, &s->wallmask[c]);
        int k = set_count(s, &m);
        freec[c] = k == 0;
        unc[c] = k > 0 && k < n;
        d[c] = -1;
    }
    int head = 0, tail = 0;
    d[v] = 0;
    queue[tail++] = (int16_t)v;
    while (head < tail) {
        int x = queue[head++];
        for (int i = 0; i < 4; i++) {
            int y = s->succ[x][i];
            if (y >= 0 && freec[y] && d[y] < 0) {
                d[y] = d[x] + 1;
                queue[tail++] = (int16_t)y;
            }
        }
    }
    double best = d[s->goal] >= 0 ? (double)d[s->goal] : INFINITY;
    int best_u = -1, best_c = -1;
    probe_t *probes = (probe_t *)malloc(sizeof(probe_t) * 4 * (size_t)tail + sizeof(probe_t));
    if (!probes) { s->failed = 2; PyErr_NoMemory(); return INFINITY; }
    int np = 0;
    for (int qi = 0; qi < tail; qi++) {
        int u = queue[qi];
        for (int i = 0; i < 4; i++) {
            int c = s->succ[u][i];
            if (c < 0 || !unc[c]) continue;
            set_t minus, plus;
            set_and(s, &minus, a, &s->wallmask[c]);
            set_andnot(s, &plus, a, &s->wallmask[c]);
            const double km = set_mass(s, &minus), kp = s->weight ? set_mass(s, &plus) : mass - km;
            double lb = d[u] + 1 + (km * bound(s, u, &minus, km) + kp * bound(s, c, &plus, kp)) / mass;
            probes[np].lb = lb;
            probes[np].u = (int16_t)u;
            probes[np].c = (int16_t)c;
            np++;
        }
    }
    if (s->failed) { free(probes); return INFINITY; }  /* a group value's search ran out of budget */
    qsort(probes, np, sizeof(probe_t), cmp_probe);
    double limit = best < cap ? best : cap;
    double lower = INFINITY;  /* least proven lower bound among refuted probes */
    int i;
    for (i = 0; i < np; i++) {
        if (probes[i].lb >= limit - EPS) break;
        int u = probes[i].u, c = probes[i].c;
        set_t minus, plus;
        set_and(s, &minus, a, &s->wallmask[c]);
        set_andnot(s, &plus, a, &s->wallmask[c]);
        const double km = set_mass(s, &minus), kp = s->weight ? set_mass(s, &plus) : mass - km;
        double pm = km / mass, pp = kp / mass, base = d[u] + 1;
        double hm = bound(s, u, &minus, km), hp = bound(s, c, &plus, kp);
        /* the outcome with the larger share first (f), then the other (o): the first decides more
         * of the probe's value, and each is searched only below what would still beat `limit` */
        const int cell[2] = {u, c};
        const set_t *sub[2] = {&minus, &plus};
        const double p[2] = {pm, pp}, hb[2] = {hm, hp};
        const int f = pm >= pp ? 0 : 1, o = 1 - f;
        double val[2], value;
        val[f] = solve(s, cell[f], sub[f], s->plain ? INFINITY : (limit - base - p[o] * hb[o]) / p[f]);
        if (s->failed) break;
        if (base + p[f] * val[f] + p[o] * hb[o] >= limit - EPS) {
            value = base + p[f] * val[f] + p[o] * hb[o];
            if (value < lower) lower = value;
            continue;
        }
        val[o] = solve(s, cell[o], sub[o], s->plain ? INFINITY : (limit - base - p[f] * val[f]) / p[o]);
        if (s->failed) break;
        value = base + pm * val[0] + pp * val[1];
        if (value < limit - EPS) {
            best = value;
            best_u = u;
            best_c = c;
            limit = best < cap ? best : cap;
        } else if (value < lower) {
            lower = value;
        }
    }
    double first_unexplored = i < np ? probes[i].lb : INFINITY;
    free(probes);
    if (s->failed) return INFINITY;
    /* the lookups below may have grown the table: find the entry again */
    entry_t *e = lookup(s, v, a, 1);
    if (!e) { s->failed = 2; PyErr_NoMemory(); return INFINITY; }
    if (best < cap - EPS) {  /* every other choice is proved >= best */
        e->exact = 1;
        e->value = best;
        e->u = (int16_t)best_u;
        e->c = (int16_t)best_c;
        return best;
    }
    double lb = best;
    if (lower < lb) lb = lower;
    if (first_unexplored < lb) lb = first_unexplored;
    if (lb > e->value) e->value = lb;
    return e->value;
}

static double solve(Solver *s, int v, const set_t *a, double cap) {
    int tv;
    set_t ta;
    if (transposed(s, v, a, &tv, &ta)) return solve(s, tv, &ta, cap);
    if (v == s->goal) return 0.0;
    int n = set_count(s, a);
    if (n == 1) return (double)s->dist[(size_t)v * s->n + first_world(s, a)];
    entry_t *e = lookup(s, v, a, 0);
    if (e && (e->exact || e->value >= cap - EPS)) return e->value;
    s->nodes++;
    if (s->nodes > s->budget) { s->failed = 1; return INFINITY; }
    if ((s->nodes & ((1 << 10) - 1)) == 0) {  /* a seconds_budget of 1 ms is checked within it */
        if (PyErr_CheckSignals() < 0) { s->failed = 2; return INFINITY; }
        if (s->progress) {
            PyObject *r = PyObject_CallFunction(s->progress, "Ln", s->nodes, (Py_ssize_t)s->used);
            if (!r) { s->failed = 2; return INFINITY; }
            Py_DECREF(r);
        }
    }
    return search(s, v, a, cap);
}

/* -- the Python type ----------------------------------------------------------------------- */

static PyObject *BudgetError;

static int read_buffer(PyObject *obj, Py_buffer *view, Py_ssize_t itemsize, Py_ssize_t count, const char *what) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (view->len != itemsize * count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd bytes, got %zd", what, itemsize * count, view->len);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* A copy of the optional array obj (count items of itemsize bytes), or NULL for None; -1 on error. */
static int copy_optional(PyObject *obj, Py_ssize_t itemsize, Py_ssize_t count, const char *what, void **dst) {
    *dst = NULL;
    if (obj == Py_None) return 0;
    Py_buffer view;
    if (read_buffer(obj, &view, itemsize, count, what) < 0) return -1;
    *dst = malloc((size_t)(itemsize * count));
    if (!*dst) { PyBuffer_Release(&view); PyErr_NoMemory(); return -1; }
    memcpy(*dst, view.buf, (size_t)(itemsize * count));
    PyBuffer_Release(&view);
    return 0;
}

/* Solver(walls: uint8[n, H*W], dist: int32[H*W, n], group_of: int16[n], cross: uint8[G, H*W],
 *        shape: (H, W), goal: int, perm: int16[n] | None, budget: int, progress: callable | None,
 *        plain: int, tight: int (group-value bound, where groups are small enough),
 *        weights: float64[n] (all > 0) | None (uniform)) */
static int Solver_init(Solver *s, PyObject *args, PyObject *kw) {
    PyObject *walls, *dist, *group_of, *cross, *perm, *progress, *weights = Py_None;
    int h, w, goal, ngroups, plain = 0, tight = 1;
    long long budget;
    if (!PyArg_ParseTuple(args, "OOOOi(ii)iOLO|iiO", &walls, &dist, &group_of, &cross, &ngroups, &h, &w, &goal,
                          &perm, &budget, &progress, &plain, &tight, &weights))
        return -1;
    Py_buffer bw, bd, bg, bc;
    if (PyObject_GetBuffer(walls, &bw, PyBUF_C_CONTIGUOUS) < 0) return -1;
    int ncell = h * w;
    if (ncell > MAXC || ncell <= 0 || bw.len % ncell) {
        PyBuffer_Release(&bw);
        PyErr_Format(PyExc_ValueError, "the compiled exact solver takes grids of up to %d cells", MAXC);
        return -1;
    }
    int n = (int)(bw.len / ncell);
    if (n < 1 || n > 64 * MAXW) {
        PyBuffer_Release(&bw);
        PyErr_Format(PyExc_ValueError, "the compiled exact solver takes 1 to %d worlds, got %d", 64 * MAXW, n);
        return -1;
    }
    if (read_buffer(dist, &bd, 4, (Py_ssize_t)n * ncell, "dist") < 0) { PyBuffer_Release(&bw); return -1; }
    if (read_buffer(group_of, &bg, 2, n, "group_of") < 0) { PyBuffer_Release(&bw); PyBuffer_Release(&bd); return -1; }
    if (read_buffer(cross, &bc, 1, (Py_ssize_t)ngroups * ncell, "cross") < 0) {
        PyBuffer_Release(&bw); PyBuffer_Release(&bd); PyBuffer_Release(&bg); return -1;
    }
    s->n = n; s->h = h; s->w = w; s->ncell = ncell; s->goal = goal; s->ngroups = ngroups;
    s->nwords = (n + 63) / 64;
    memset(s->wallmask, 0, sizeof(s->wallmask));
    const uint8_t *wl = (const uint8_t *)bw.buf;
    for (int k = 0; k < n; k++)
        for (int c = 0; c < ncell; c++)
            if (wl[(size_t)k * ncell + c]) s->wallmask[c].b[k >> 6] |= 1ull << (k & 63);
    s->dist = (int32_t *)malloc(sizeof(int32_t) * (size_t)n * ncell);
    s->groupmask = (set_t *)calloc(ngroups ? ngroups : 1, sizeof(set_t));
    s->cross = (uint8_t *)malloc((size_t)ngroups * ncell + 1);
    memcpy(s->dist, bd.buf, sizeof(int32_t) * (size_t)n * ncell);
    memcpy(s->cross, bc.buf, (size_t)ngroups * ncell);
    const int16_t *go = (const int16_t *)bg.buf;
    for (int k = 0; k < n; k++) s->groupmask[go[k]].b[k >> 6] |= 1ull << (k & 63);
    s->gsize = (int *)calloc(ngroups ? ngroups : 1, sizeof(int));
    s->gmax = 0;
    for (int k = 0; k < n; k++) s->gsize[go[k]]++;
    for (int g = 0; g < ngroups; g++) if (s->gsize[g] > s->gmax) s->gmax = s->gsize[g];
    s->gworlds = NULL;
    s->gvalue = NULL;
    size_t cells = (size_t)ngroups * ncell << (s->gmax < 16 ? s->gmax : 16);
    if (tight && s->gmax >= 2 && s->gmax <= 12 && cells * sizeof(double) <= (256u << 20)) {
        s->gworlds = (int16_t *)malloc(sizeof(int16_t) * (size_t)ngroups * s->gmax);
        s->gvalue = (double *)malloc(cells * sizeof(double));
        for (size_t i = 0; i < cells; i++) s->gvalue[i] = NAN;
        int *fill = (int *)calloc(ngroups, sizeof(int));
        for (int k = 0; k < n; k++) s->gworlds[go[k] * s->gmax + fill[go[k]]++] = (int16_t)k;
        free(fill);
    }
    PyBuffer_Release(&bw); PyBuffer_Release(&bd); PyBuffer_Release(&bg); PyBuffer_Release(&bc);
    if (copy_optional(weights, 8, n, "weights", (void **)&s->weight) < 0) return -1;
    if (copy_optional(perm, 2, n, "perm", (void **)&s->perm) < 0) return -1;
    for (int c = 0; c < ncell; c++) {
        int x = c % w, y = c / w;
        s->tcell[c] = (int16_t)(h == w ? x * w + y : c);
        const int dx[4] = {0, 1, 0, -1}, dy[4] = {-1, 0, 1, 0};
        for (int i = 0; i < 4; i++) {
            int nx = x + dx[i], ny = y + dy[i];
            s->succ[c][i] = (int16_t)(nx >= 0 && nx < w && ny >= 0 && ny < h ? ny * w + nx : -1);
        }
    }
    s->table = NULL; s->cap = 0; s->used = 0; s->nodes = 0; s->budget = budget; s->failed = 0; s->plain = plain;
    Py_XINCREF(progress == Py_None ? NULL : progress);
    s->progress = progress == Py_None ? NULL : progress;
    if (grow(s) < 0) { PyErr_NoMemory(); return -1; }
    return 0;
}

static void Solver_dealloc(Solver *s) {
    free(s->dist); free(s->groupmask); free(s->cross); free(s->perm); free(s->table);
    free(s->gsize); free(s->gworlds); free(s->gvalue); free(s->weight);
    Py_XDECREF(s->progress);
    Py_TYPE(s)->tp_free((PyObject *)s);
}

static int read_set(Solver *s, PyObject *worlds, set_t *a) {
    Py_buffer b;
    if (PyObject_GetBuffer(worlds, &b, PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (b.itemsize != 8 || b.len % 8) { PyBuffer_Release(&b); PyErr_SetString(PyExc_ValueError, "worlds: int64 indices"); return -1; }
    memset(a, 0, sizeof(set_t));
    const int64_t *idx = (const int64_t *)b.buf;
    for (Py_ssize_t i = 0; i < b.len / 8; i++) {
        if (idx[i] < 0 || idx[i] >= s->n) { PyBuffer_Release(&b); PyErr_SetString(PyExc_IndexError, "world index out of range"); return -1; }
        a->b[idx[i] >> 6] |= 1ull << (idx[i] & 63);
    }
    PyBuffer_Release(&b);
    if (!set_count(s, a)) { PyErr_SetString(PyExc_ValueError, "an empty set of worlds"); return -1; }
    return 0;
}

/* choice(v, worlds) -> (value, u, c): the optimum and its decision (-1, -1: walk to the goal). */
static PyObject *Solver_choice(Solver *s, PyObject *args) {
    int v;
    PyObject *worlds;
    if (!PyArg_ParseTuple(args, "iO", &v, &worlds)) return NULL;
    if (v < 0 || v >= s->ncell) { PyErr_SetString(PyExc_IndexError, "cell out of range"); return NULL; }
    set_t a;
    if (read_set(s, worlds, &a) < 0) return NULL;
    s->failed = 0;
    int tv;
    set_t ta;
    int flip = transposed(s, v, &a, &tv, &ta);
    if (flip) { v = tv; a = ta; }
    double value = solve(s, v, &a, INFINITY);
    if (s->failed == 1) {
        PyErr_Format(BudgetError, "exact search exceeded its budget of %lld nodes on a belief of %d worlds; "
                     "raise node_budget or use a smaller belief set", s->budget, s->n);
        return NULL;
    }
    if (s->failed) return NULL;
    int u = -1, c = -1;
    if (v != s->goal && set_count(s, &a) > 1) {
        entry_t *e = lookup(s, v, &a, 0);
        if (e) { u = e->u; c = e->c; }
    }
    if (flip) {
        if (u >= 0) u = s->tcell[u];
        if (c >= 0) c = s->tcell[c];
    }
    return Py_BuildValue("dii", value, u, c);
}

static PyObject *Solver_get_nodes(Solver *s, void *closure) { return PyLong_FromLongLong(s->nodes); }
static PyObject *Solver_get_entries(Solver *s, void *closure) { return PyLong_FromSize_t(s->used); }
static PyObject *Solver_get_symmetric(Solver *s, void *closure) { return PyBool_FromLong(s->perm != NULL); }

static PyMethodDef Solver_methods[] = {
    {"choice", (PyCFunction)Solver_choice, METH_VARARGS, "choice(cell, worlds) -> (value, u, c)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Solver_getset[] = {
    {"nodes", (getter)Solver_get_nodes, NULL, "belief states expanded so far", NULL},
    {"entries", (getter)Solver_get_entries, NULL, "memo entries", NULL},
    {"symmetric", (getter)Solver_get_symmetric, NULL, "transposed states share entries", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject SolverType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "ink.planners._exact.Solver",
    .tp_basicsize = sizeof(Solver),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The exact solver's compiled search (see ink/planners/exact.py).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Solver_init,
    .tp_dealloc = (destructor)Solver_dealloc,
    .tp_methods = Solver_methods,
    .tp_getset = Solver_getset,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_exact", NULL, -1, NULL};

PyMODINIT_FUNC PyInit__exact(void) {
    if (PyType_Ready(&SolverType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&SolverType);
    PyModule_AddObject(m, "Solver", (PyObject *)&SolverType);
    BudgetError = PyErr_NewException("ink.planners._exact.BudgetError", PyExc_RuntimeError, NULL);
    PyModule_AddObject(m, "BudgetError", BudgetError);
    return m;
}
