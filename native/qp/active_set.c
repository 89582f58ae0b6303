/* The guessed active set of the position QP, in C: sim/planner/active_set_native.py's kernel.
 *
 * min 1/2 z'Hz + g'z  s.t.  l <= Cz <= u, from a guess of the active rows A (and their
 * sides: +1 at u, -1 at l). The same primal-dual active-set iteration as
 * sim/planner/active_set.py (ActiveSetQp.solve), with H's Cholesky factor L (H = L L')
 * in place of H's inverse:
 *
 *     Y = L^-1 C_A',  (Y'Y) lam_A = C_A z_u - b_A,  z = z_u - L^-T (Y lam_A),  z_u = -H^-1 g,
 *
 * a row violated by more than eps_abs joins A, a multiplier of the wrong sign leaves it
 * (but for an equality row, l = u), at most max_passes changes. The point is accepted on
 * proxsuite's stopping test at eps_rel = 0: every row within eps_abs of its bounds and
 * ||Hz + g + C'lam||_inf <= eps_abs. The factor is computed at the first call of a problem
 * and kept in its buffer (`factored`).
 *
 * One call per solve through ctypes: every array and size is in one struct that the
 * Python side fills once per problem (its NumPy buffers), so a call converts one pointer.
 * Plain C99, no dependencies: it compiles in well under a second.
 */
#include <math.h>
#include <stdint.h>

#if defined(_WIN32)
#define SIM_EXPORT __declspec(dllexport)
#else
#define SIM_EXPORT __attribute__((visibility("default")))
#endif

/* The layout of sim/planner/active_set_native.py's _Problem (ctypes.Structure). */
typedef struct {
    int64_t n;          /* variables */
    int64_t n_in;       /* rows of C */
    int64_t max_passes; /* active-set changes tried */
    int64_t factored;   /* in/out: 1 once `factor` holds L */
    double eps_abs;
    const double *h;     /* n x n, row-major */
    double *factor;      /* n x n: L, row-major (lower triangle) */
    const double *g;     /* n */
    const double *c;     /* n_in x n, row-major */
    const double *lower; /* n_in */
    const double *upper; /* n_in */
    const double *guess; /* n_in: the guess, per row -1, 0 or +1 */
    double *active;      /* n_in: the active set of the passes (out: the point's) */
    double *z;           /* n: out */
    double *lambda;      /* n_in: out, zero off the active rows */
    double *work;        /* (n_in + 4) n + n_in (n_in + 3) doubles */
    int64_t *rows;       /* n_in */
    int64_t passes;      /* out */
} Problem;

#define SIM_ABI_VERSION 2

SIM_EXPORT int64_t sim_active_set_abi(void) { return SIM_ABI_VERSION; }

/* a'b, in four running sums: a dot's latency, not its arithmetic, bounds these loops. */
static double dot(int64_t n, const double *a, const double *b) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int64_t q = 0;
    for (; q + 4 <= n; q += 4) {
        s0 += a[q] * b[q];
        s1 += a[q + 1] * b[q + 1];
        s2 += a[q + 2] * b[q + 2];
        s3 += a[q + 3] * b[q + 3];
    }
    for (; q < n; ++q) s0 += a[q] * b[q];
    return (s0 + s1) + (s2 + s3);
}

/* L L' = h; 0 if h is not positive definite (to round-off). */
static int cholesky(int64_t n, const double *h, double *l) {
    for (int64_t i = 0; i < n; ++i) {
        for (int64_t j = 0; j <= i; ++j) {
            double s = h[i * n + j] - dot(j, l + i * n, l + j * n);
            if (i == j) {
                if (!(s > 0.0)) return 0; /* NaN fails too */
                l[i * n + i] = sqrt(s);
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    return 1;
}

/* x = L^-1 b in place. */
static void forward(int64_t n, const double *l, double *x) {
    for (int64_t i = 0; i < n; ++i) {
        x[i] = (x[i] - dot(i, l + i * n, x)) / l[i * n + i];
    }
}

/* x = L^-T b in place (by rows of L: updates, not running sums). */
static void backward(int64_t n, const double *l, double *x) {
    for (int64_t i = n - 1; i >= 0; --i) {
        const double *row = l + i * n;
        const double x_i = x[i] / row[i];
        x[i] = x_i;
        for (int64_t q = 0; q < i; ++q) x[q] -= row[q] * x_i;
    }
}

/* a x = b for a small symmetric positive definite a (m x m, overwritten), x in b;
 * 0 if a pivot is below 1e-13 of the largest diagonal (a singular guess). */
static int solve_small(int64_t m, double *a, double *b) {
    double largest = 0.0;
    for (int64_t i = 0; i < m; ++i)
        if (a[i * m + i] > largest) largest = a[i * m + i];
    double tiny = 1e-13 * largest;
    for (int64_t i = 0; i < m; ++i) { /* Cholesky, a = R R', R in the lower triangle */
        for (int64_t j = 0; j <= i; ++j) {
            double s = a[i * m + j];
            for (int64_t q = 0; q < j; ++q) s -= a[i * m + q] * a[j * m + q];
            if (i == j) {
                if (!(s > tiny)) return 0; /* NaN fails too */
                a[i * m + i] = sqrt(s);
            } else {
                a[i * m + j] = s / a[j * m + j];
            }
        }
    }
    forward(m, a, b);
    backward(m, a, b);
    return 1;
}

/* Factor the problem's H into its factor buffer now (once), as the first solve would;
 * 0 if H is not positive definite. */
SIM_EXPORT int64_t sim_active_set_factor(Problem *p) {
    if (!p->factored) {
        if (!cholesky(p->n, p->h, p->factor)) return 0;
        p->factored = 1;
    }
    return 1;
}

/* 1: z, lambda, active and passes hold the optimum; 0: the guess did not converge, the
 * system was singular or H is not positive definite (the caller solves with proxsuite). */
SIM_EXPORT int64_t sim_active_set_solve(Problem *p) {
    const int64_t n = p->n, n_in = p->n_in;
    const double eps = p->eps_abs;
    const double *c = p->c, *lower = p->lower, *upper = p->upper;
    double *l = p->factor, *z = p->z, *lam = p->lambda, *active = p->active;
    double *z_free = p->work;           /* n */
    double *step = z_free + n;          /* n */
    double *cz = step + n;              /* n_in, then n spare for the residual */
    double *residual = cz + n_in;       /* n */
    double *y = residual + n;           /* n_in x n: rows L^-1 c_r */
    double *m_a = y + n_in * n;         /* n_in x n_in */
    double *gap = m_a + n_in * n_in;    /* n_in */
    int64_t *rows = p->rows;

    if (!p->factored) {
        if (!cholesky(n, p->h, l)) return 0;
        p->factored = 1;
    }
    for (int64_t r = 0; r < n_in; ++r) active[r] = p->guess[r];
    for (int64_t i = 0; i < n; ++i) z_free[i] = -p->g[i];
    forward(n, l, z_free);
    backward(n, l, z_free);

    for (int64_t passes = 1; passes <= p->max_passes + 1; ++passes) {
        int64_t m = 0;
        for (int64_t r = 0; r < n_in; ++r)
            if (active[r] != 0.0) rows[m++] = r;
        int64_t n_wrong = 0;
        for (int64_t i = 0; i < n; ++i) z[i] = z_free[i];
        if (m) {
            for (int64_t a = 0; a < m; ++a) {
                const int64_t r = rows[a];
                double *y_a = y + a * n;
                for (int64_t q = 0; q < n; ++q) y_a[q] = c[r * n + q];
                forward(n, l, y_a);
                gap[a] = dot(n, c + r * n, z_free) - (active[r] > 0.0 ? upper[r] : lower[r]);
            }
            for (int64_t a = 0; a < m; ++a)
                for (int64_t b = 0; b <= a; ++b) m_a[a * m + b] = m_a[b * m + a] =
                    dot(n, y + a * n, y + b * n);
            if (!solve_small(m, m_a, gap)) return 0;
            for (int64_t q = 0; q < n; ++q) step[q] = 0.0;
            for (int64_t a = 0; a < m; ++a)
                for (int64_t q = 0; q < n; ++q) step[q] += y[a * n + q] * gap[a];
            backward(n, l, step);
            for (int64_t q = 0; q < n; ++q) z[q] -= step[q];
            for (int64_t a = 0; a < m; ++a) {
                const int64_t r = rows[a];
                if (gap[a] * active[r] < 0.0 && !(lower[r] >= upper[r])) ++n_wrong;
            }
        }
        int64_t n_out = 0;
        for (int64_t r = 0; r < n_in; ++r) {
            cz[r] = dot(n, c + r * n, z);
            if (cz[r] > upper[r] + eps || cz[r] < lower[r] - eps) ++n_out;
        }
        if (!(n_wrong || n_out)) {
            for (int64_t r = 0; r < n_in; ++r) lam[r] = 0.0;
            for (int64_t a = 0; a < m; ++a) lam[rows[a]] = gap[a];
            double worst = 0.0;
            for (int64_t i = 0; i < n; ++i) {
                double s = dot(n, p->h + i * n, z) + p->g[i];
                for (int64_t a = 0; a < m; ++a) s += c[rows[a] * n + i] * gap[a];
                residual[i] = s;
                double mag = fabs(s);
                if (!(mag <= worst)) worst = mag; /* NaN propagates */
            }
            if (!(worst <= eps)) return 0;
            p->passes = passes;
            return 1;
        }
        for (int64_t a = 0; a < m; ++a) {
            const int64_t r = rows[a];
            if (gap[a] * active[r] < 0.0 && !(lower[r] >= upper[r])) active[r] = 0.0;
        }
        for (int64_t r = 0; r < n_in; ++r) {
            if (cz[r] > upper[r] + eps) active[r] = 1.0;
            else if (cz[r] < lower[r] - eps) active[r] = -1.0;
        }
    }
    return 0;
}
