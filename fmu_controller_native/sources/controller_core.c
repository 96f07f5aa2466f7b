/* The adaptive sliding controller's core in C99: see controller_core.h. Each function names the Python
 * function it follows; the order of the floating-point operations is the Python's (compile with
 * -ffp-contract=off: a fused multiply-add would round differently). */
#include "controller_core.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.141592653589793  /* math.pi */
/* A double's partials in Shewchuk's sum never exceed this many: they do not overlap, and the exponent range
 * (2098 bits) holds at most 40 non-overlapping 53-bit mantissas */
#define PARTIALS 48
/* A grid of more Gaussians than this is refused (the Python's limit is memory) */
#define MAX_GAUSSIANS 1000000L
#define MAX_ORDER 4

/* Levant's lambda_0 ... lambda_n per order n (fmu_controller/differentiator.py, GAINS) */
static const double GAINS[MAX_ORDER + 1][MAX_ORDER + 1] = {
    {0.0}, {1.1, 1.5}, {1.1, 2.12, 2.0}, {1.1, 3.06, 4.16, 3.0}, {1.1, 4.57, 9.30, 10.03, 5.0}};

/* -- math.fsum ------------------------------------------------------------------------------------------ */
typedef struct {
    double p[PARTIALS];
    int n;
    double special, inf_sum;
} fsum_acc;

static void fsum_start(fsum_acc *a) {
    a->n = 0;
    a->special = 0.0;
    a->inf_sum = 0.0;
}

static void fsum_add(fsum_acc *a, double x) {
    double xsave = x;
    int i = 0, j;
    for (j = 0; j < a->n; j++) {
        double y = a->p[j], hi, lo;
        if (fabs(x) < fabs(y)) {
            double t = x;
            x = y;
            y = t;
        }
        hi = x + y;
        lo = y - (hi - x);
        if (lo != 0.0) a->p[i++] = lo;
        x = hi;
    }
    a->n = i;
    if (x != 0.0) {
        if (!isfinite(x)) {
            /* an infinite or NaN term, or an overflow (where CPython raises OverflowError) */
            if (isinf(xsave)) a->inf_sum += xsave;
            a->special += isfinite(xsave) ? x : xsave;
            a->n = 0;
        } else if (a->n < PARTIALS) {
            a->p[a->n++] = x;
        }
    }
}

static double fsum_result(fsum_acc *a) {
    double hi = 0.0, lo = 0.0;
    int n = a->n;
    if (a->special != 0.0 || isnan(a->special)) return isnan(a->inf_sum) ? NAN : a->special;
    if (n > 0) {
        hi = a->p[--n];
        /* sum from the top while exact; then make the half-even rounding work across the partials left */
        while (n > 0) {
            double x = hi, y = a->p[--n];
            hi = x + y;
            lo = y - (hi - x);
            if (lo != 0.0) break;
        }
        if (n > 0 && ((lo < 0.0 && a->p[n - 1] < 0.0) || (lo > 0.0 && a->p[n - 1] > 0.0))) {
            double y = lo * 2.0, x = hi + y;
            if (y == x - hi) hi = x;
        }
    }
    return hi;
}

double ctrl_fsum(const double *x, size_t n) {
    fsum_acc a;
    size_t k;
    fsum_start(&a);
    for (k = 0; k < n; k++) fsum_add(&a, x[k]);
    return fsum_result(&a);
}

/* reductions.dot: fsum of the rounded products */
static double dot(const double *a, const double *b, int n) {
    fsum_acc acc;
    int k;
    fsum_start(&acc);
    for (k = 0; k < n; k++) fsum_add(&acc, a[k] * b[k]);
    return fsum_result(&acc);
}

static double norm(const double *a, int n) { return sqrt(dot(a, a, n)); }

/* (T^T x)_col for the n x n matrix T in rows: reductions.dot of T's column col with x */
static double column_dot(const double *T, int col, const double *x, int n) {
    fsum_acc acc;
    int j;
    fsum_start(&acc);
    for (j = 0; j < n; j++) fsum_add(&acc, T[(size_t)j * (size_t)n + (size_t)col] * x[j]);
    return fsum_result(&acc);
}

/* -- the core's data ------------------------------------------------------------------------------------ */
typedef struct {
    int size;            /* N */
    double *centres;     /* N x dimension, itertools.product order (the last dimension fastest) */
    double gain;         /* pi sigma^2 */
} basis;

typedef struct {
    int order;           /* n; 0: none (r = 1 without extra order: y alone) */
    double lipschitz;
    int started;         /* 0: z not yet set (Python's z = None) */
    double z[MAX_ORDER + 1];
    double next[MAX_ORDER + 1];
} differentiator;

struct ctrl_core {
    /* design */
    int m, dim, sum_r, integrating, linear, has_range, has_rate, has_transform;
    int *r, *f_nodes, *mu_nodes, *centre_at_start, *centre_reference;
    double *lambda, *k_f, *k_I, *k_lin, *k_layer, *lipschitz, *cmin, *cmax, *crate, *transform, *nominal_centre, *scale, *weights;
    int *weight_at;      /* per output, where its surface weights start in weights (r_i each) */
    int *measured_at;    /* per output, where its measurements start in the flat input (and in errors) */
    int *reference_at;
    double k_pd, sigma_v, sigma_f, sigma_mu, delta_mu, Delta, b, design_Phi, k_mu, mu_initial, max_step;
    int measurement;
    int *n_measured;     /* per output, how many of its orders are measured (measured_orders, fixed at creation) */
    int filtering;       /* a crossover kappa_i > 0 and more than y measured (measurement = 0 or 2) */
    double *kappa;       /* per output, the complementary filter's crossover [1/s]; 0: none */
    double *lead;        /* per output, the lead tau of its measured orders [s]; 0: none */
    int leading;         /* a lead tau_i > 0 */
    int blending;        /* a blend rate a_i > 0 */
    double *blend_rate;  /* per output, a_i [1/s] */
    int protected_input, protected_output;      /* from 1; protected_input 0: no protection */
    double protection_limit, protection_gain, protection_lead;
    basis f, mu;
    /* state */
    double *centre, *theta_f, *theta_mu, *previous, *integral, last_step;
    double Phi;          /* the boundary layer in use: design_Phi widened by last_step beyond max_step, and to
                          * layer_gain / the differentiators' bandwidths */
    double layer_gain;   /* G [units of Phi per s]; 0: no widening by the innovations */
    int widening;        /* layer_gain > 0 and a differentiator */
    double *innovation;  /* per output, its differentiator's mean innovation |y - z_0| (0 without one) */
    int *previous_known, has_previous, hysteresis;
    differentiator *diff;
    int filtered_started;  /* 0: no step yet (Python's filtered = None) */
    double *filtered;      /* per output at measured_at, the filters' y^ of its orders below the highest */
    double *raw;           /* the measured orders and the estimates above them at the last input terms (sum r): what the
                            * filters and the differentiators take in */
    double elapsed;        /* the time since the first step [s]: the blend's clock */
    int blend_started;     /* 0: the blend's coefficients not yet fixed (Python's blend = None) */
    double *blend;         /* per output, c_0..c_(r_i - 1) (at weight_at[i]) */
    double *blended;       /* p, p', ..., p^(r) of one output (max r + 1) */
    double *blend_now;     /* the coefficients one evaluation uses (max r), and q of blend_derivatives (max r) */
    double excess;         /* dz(x + tau x') of the protected input at the last input terms */
    int has_previous_excess;
    double previous_excess;
    double protected_now;      /* the protected input x at the last input terms */
    double previous_protected; /* x at the last committed step (with previous_excess) */
    int in_layer;              /* any(k_layer): the in-layer feedback of section 18 */
    double layer_filter;       /* its low-pass time constant T [s] */
    int has_layer_filtered;    /* 0 before the first committed step (Python's layer_filtered = None) */
    double *layer_filtered;    /* S~ at the last committed step (m) */
    double *layer_now;         /* S~ at the last law (m) */
    /* the input terms: errors (sum r), S, S_e, v, samples (m), g_f (N_f), g_mu (N_mu); law terms lS, lS_e, lv */
    double *errors, *S, *S_e, *v, *samples, *g_f, *g_mu, *lS, *lS_e, *lv, *z, *d, *measured;
    double S_norm, v_norm, lS_norm, lv_norm;
    int terms_valid;
    /* the signals of the last law */
    double *u, *u_law, *w, *f_a, *work, *drift, mu_a, mu_c, u_bar, rho;
    int sign, limited, signals_valid;
    char message[CTRL_MESSAGE_SIZE];
};

/* -- Python's repr, for the messages ---------------------------------------------------------------------- */
typedef struct {
    char *text;
    size_t size, used;
} writer;

static void put(writer *w, const char *format, ...) {
    va_list args;
    int n;
    if (w->used >= w->size) return;
    va_start(args, format);
    n = vsnprintf(w->text + w->used, w->size - w->used, format, args);
    va_end(args);
    if (n > 0) w->used += (size_t)n < w->size - w->used ? (size_t)n : w->size - w->used - 1;
}

/* repr(float): the shortest digits that read back to x, laid out as CPython does ('r' format) */
static void put_real(writer *w, double x) {
    char buffer[40], digits[24];
    int precision, exponent, count = 0, k;
    const char *c;
    if (isnan(x)) {
        put(w, "nan");
        return;
    }
    if (isinf(x)) {
        put(w, x > 0 ? "inf" : "-inf");
        return;
    }
    for (precision = 1; precision <= 17; precision++) {
        snprintf(buffer, sizeof buffer, "%.*e", precision - 1, x);
        if (strtod(buffer, NULL) == x) break;
    }
    for (c = buffer; *c && *c != 'e'; c++)
        if (*c >= '0' && *c <= '9') digits[count++] = *c;
    digits[count] = '\0';
    exponent = atoi(c + 1);
    if (exponent < -4 || exponent >= 16) {
        put(w, "%s", buffer);  /* d[.ddd]e+XX, as CPython's */
        return;
    }
    if (x < 0 || (x == 0 && signbit(x))) put(w, "-");
    if (exponent < 0) {
        put(w, "0.");
        for (k = 0; k < -exponent - 1; k++) put(w, "0");
        put(w, "%s", digits);
        return;
    }
    for (k = 0; k <= exponent; k++) put(w, "%c", k < count ? digits[k] : '0');
    put(w, ".");
    if (count > exponent + 1)
        put(w, "%s", digits + exponent + 1);
    else
        put(w, "0");
}

/* repr(tuple): (a, b) or (a,) */
static void put_reals(writer *w, const double *x, int n) {
    int k;
    put(w, "(");
    for (k = 0; k < n; k++) {
        if (k) put(w, ", ");
        put_real(w, x[k]);
    }
    put(w, n == 1 ? ",)" : ")");
}

static void put_integers(writer *w, const int *x, int n) {
    int k;
    put(w, "(");
    for (k = 0; k < n; k++) put(w, k ? ", %d" : "%d", x[k]);
    put(w, n == 1 ? ",)" : ")");
}

/* -- ControllerParameters.check ------------------------------------------------------------------------- */
static int all_finite(const double *x, int n) {
    int k;
    for (k = 0; x && k < n; k++)
        if (!isfinite(x[k])) return 0;
    return 1;
}

/* parameters.MAX_TRANSFORM_CONDITION */
#define MAX_TRANSFORM_CONDITION 1e8

/* parameters._infinity_norm of the n x n block at a (rows of `stride`): each row summed from the left */
static double infinity_norm(const double *a, int n, int stride) {
    double largest = 0.0;
    int j, k;
    for (j = 0; j < n; j++) {
        double total = 0.0;
        for (k = 0; k < n; k++) total = total + fabs(a[(size_t)j * (size_t)stride + (size_t)k]);
        largest = total > largest ? total : largest;
    }
    return largest;
}

/* parameters.transform_condition: cond(T) in the infinity norm (inf: singular, or the elimination overflows),
 * T^-1 by Gauss-Jordan elimination with partial pivoting on [T | I]; -1 when memory runs out */
static double transform_condition(const double *T, int m) {
    int n = 2 * m, j, k, col, pivot;
    double *a = malloc(sizeof(double) * (size_t)m * (size_t)n), norm_T, cond;
    if (!a) return -1.0;
    for (j = 0; j < m; j++)
        for (k = 0; k < n; k++) a[j * n + k] = k < m ? T[j * m + k] : k - m == j ? 1.0 : 0.0;
    norm_T = infinity_norm(a, m, n);
    for (k = 0; k < m; k++) {
        double p;
        for (pivot = k, j = k + 1; j < m; j++)
            if (fabs(a[j * n + k]) > fabs(a[pivot * n + k])) pivot = j;
        if (a[pivot * n + k] == 0.0) {
            free(a);
            return INFINITY;
        }
        for (col = 0; col < n; col++) {  /* swap rows k and pivot */
            double t = a[k * n + col];
            a[k * n + col] = a[pivot * n + col];
            a[pivot * n + col] = t;
        }
        p = a[k * n + k];
        for (col = 0; col < n; col++) a[k * n + col] = a[k * n + col] / p;
        for (j = 0; j < m; j++)
            if (j != k) {
                double factor = a[j * n + k];
                for (col = 0; col < n; col++) a[j * n + col] = a[j * n + col] - factor * a[k * n + col];
            }
    }
    cond = norm_T * infinity_norm(a + m, m, n);
    for (j = 0; j < m; j++)
        for (k = m; k < n; k++)
            if (!isfinite(a[j * n + k])) cond = INFINITY;
    free(a);
    return cond;
}

/* parameters.orders_below_highest: the orders of an output below y^(r-1) (y alone for r = 1), what the
 * complementary filters take in and what measurement = 2 measures */
static int orders_below_highest(int r) { return r > 1 ? r - 1 : 1; }

/* parameters.measured_orders: how many of an output's r orders are measured: all (0), y alone (1), all but the
 * highest (2) */
static int measured_orders(int r, int measurement) {
    return measurement == 0 ? r : measurement == 1 ? 1 : orders_below_highest(r);
}

int ctrl_check(const ctrl_parameters *p, char *message, size_t size) {
    static const char *const positive[] = {"k_pd", "b", "Delta", "Phi", "k_mu", "f_width", "mu_width"};
    static const char *const non_negative[] = {"sigma_v", "sigma_f", "sigma_mu", "delta_mu", "eps_mu",
                                               "protection_lead", "layer_gain", "layer_filter"};
    const double positive_values[] = {p->k_pd, p->b, p->Delta, p->Phi, p->k_mu, p->f_width, p->mu_width};
    const double non_negative_values[] = {p->sigma_v, p->sigma_f, p->sigma_mu, p->delta_mu, p->eps_mu,
                                          p->protection_lead, p->layer_gain, p->layer_filter};
    /* the fields of real values in the record's order, for the first check (a non-finite value) */
    const struct { const char *name; const double *values; int count; } reals[] = {
        {"bandwidths", p->bandwidths, p->outputs}, {"k_pd", &p->k_pd, 0}, {"sigma_v", &p->sigma_v, 0},
        {"sigma_f", &p->sigma_f, 0}, {"sigma_mu", &p->sigma_mu, 0}, {"delta_mu", &p->delta_mu, 0},
        {"Delta", &p->Delta, 0}, {"b", &p->b, 0}, {"eps_mu", &p->eps_mu, 0}, {"Phi", &p->Phi, 0},
        {"k_f", p->k_f, p->outputs}, {"k_mu", &p->k_mu, 0}, {"mu_initial", &p->mu_initial, 0},
        {"f_width", &p->f_width, 0}, {"mu_width", &p->mu_width, 0},
        {"network_centre", p->network_centre, p->dimension}, {"network_scale", p->network_scale, p->dimension},
        {"command_min", p->command_min, p->outputs}, {"command_max", p->command_max, p->outputs},
        {"command_rate", p->command_rate, p->outputs},
        {"command_transform", p->command_transform, p->outputs * p->outputs}, {"first_step", &p->first_step, 0},
        {"max_step", &p->max_step, 0}, {"k_I", p->k_I, p->outputs}, {"k_lin", p->k_lin, p->outputs},
        {"k_layer", p->k_layer, p->outputs}, {"layer_filter", &p->layer_filter, 0},
        {"lipschitz", p->lipschitz, p->outputs},
        {"layer_gain", &p->layer_gain, 0},
        {"output_filter", p->output_filter, p->outputs}, {"output_lead", p->output_lead, p->outputs},
        {"blend_rate", p->blend_rate, p->outputs},
        {"protection_limit", &p->protection_limit, 0}, {"protection_gain", &p->protection_gain, 0},
        {"protection_lead", &p->protection_lead, 0}};
    writer w;
    int m = p->outputs, k, j, top;
    double bound;
    w.text = message;
    w.size = size;
    w.used = 0;
    if (size) message[0] = '\0';
#define REFUSE(...) do { put(&w, __VA_ARGS__); return 1; } while (0)
    if (m < 1 || p->dimension < 1 || !p->relative_degrees || !p->bandwidths || !p->k_f || !p->f_nodes
        || !p->mu_nodes || !p->network_centre || !p->network_scale)
        REFUSE("the parameters need m >= 1 outputs, >= 1 network inputs and every array of their sizes");
    for (k = 0; k < (int)(sizeof reals / sizeof reals[0]); k++) {
        int count = reals[k].count ? reals[k].count : 1;
        if (reals[k].values && !all_finite(reals[k].values, count)) {
            put(&w, "%s = ", reals[k].name);
            if (reals[k].count)
                put_reals(&w, reals[k].values, count);
            else
                put_real(&w, reals[k].values[0]);
            REFUSE(" is not finite");
        }
    }
    for (k = 0; k < 7; k++)
        if (!(positive_values[k] > 0)) {
            put(&w, "%s = ", positive[k]);
            put_real(&w, positive_values[k]);
            REFUSE(" must be > 0");
        }
    for (k = 0; k < (int)(sizeof non_negative / sizeof non_negative[0]); k++)
        if (!(non_negative_values[k] >= 0)) {
            put(&w, "%s = ", non_negative[k]);
            put_real(&w, non_negative_values[k]);
            REFUSE(" must be >= 0");
        }
    for (k = 0; k < m; k++)
        if (p->relative_degrees[k] < 1) {
            put(&w, "relative_degrees = ");
            put_integers(&w, p->relative_degrees, m);
            REFUSE(" must be integers >= 1");
        }
    for (j = 0; j < 2; j++) {
        const double *values = j ? p->k_f : p->bandwidths;
        for (k = 0; k < m; k++)
            if (!(values[k] > 0)) {
                put(&w, "%s = ", j ? "k_f" : "bandwidths");
                put_reals(&w, values, m);
                REFUSE(" must hold %d values > 0", m);
            }
    }
    for (j = 0; j < 3; j++) {
        static const char *const gains[] = {"k_I", "k_lin", "k_layer"};
        const double *const all[] = {p->k_I, p->k_lin, p->k_layer};
        const double *values = all[j];
        for (k = 0; values && k < m; k++)
            if (!(values[k] >= 0)) {
                put(&w, "%s = ", gains[j]);
                put_reals(&w, values, m);
                REFUSE(" must hold %d values >= 0", m);
            }
    }
    for (j = 0; j < 2; j++) {
        const int *nodes = j ? p->mu_nodes : p->f_nodes;
        for (k = 0; k < p->dimension; k++)
            if (nodes[k] < 1) {
                put(&w, "%s = ", j ? "mu_nodes" : "f_nodes");
                put_integers(&w, nodes, p->dimension);
                REFUSE(" must be integers >= 1");
            }
    }
    if (!p->command_min != !p->command_max)
        REFUSE("command_min and command_max must be given together (or neither: no range)");
    for (k = 0; p->command_min && k < m; k++)
        if (!(p->command_min[k] < p->command_max[k])) {
            put(&w, "command_min = ");
            put_reals(&w, p->command_min, m);
            put(&w, " must be below command_max = ");
            put_reals(&w, p->command_max, m);
            return 1;
        }
    for (k = 0; p->command_rate && k < m; k++)
        if (!(p->command_rate[k] >= 0)) {
            put(&w, "command_rate = ");
            put_reals(&w, p->command_rate, m);
            REFUSE(" must be >= 0 (0: no rate limit)");
        }
    if (p->command_transform) {
        double cond = transform_condition(p->command_transform, m);
        if (cond < 0.0) REFUSE("out of memory for the check of command_transform");
        if (!(cond <= MAX_TRANSFORM_CONDITION)) {
            put(&w, "command_transform = ");
            put_reals(&w, p->command_transform, m * m);
            put(&w, " is singular or badly conditioned: cond = ");
            if (isfinite(cond))
                put(&w, "%.3g", cond);
            else
                put_real(&w, cond);  /* Python's format: inf */
            REFUSE(" (infinity norm) must be at most %.0e", MAX_TRANSFORM_CONDITION);
        }
    }
    for (j = 0; j < 2; j++) {
        double step = j ? p->max_step : p->first_step;
        if (!(step > 0)) {
            put(&w, "%s = ", j ? "max_step" : "first_step");
            put_real(&w, step);
            REFUSE(" s must be > 0");
        }
    }
    for (k = 0; p->centre_at_start && k < p->dimension; k++)
        if (p->centre_at_start[k] != 0 && p->centre_at_start[k] != 1) {
            put(&w, "centre_at_start = ");
            put_integers(&w, p->centre_at_start, p->dimension);
            REFUSE(" must hold %d values 0 or 1", p->dimension);
        }
    for (k = 0; p->centre_reference && k < p->dimension; k++)
        if (p->centre_reference[k] < 0 || p->centre_reference[k] > p->outputs) {
            put(&w, "centre_reference = ");
            put_integers(&w, p->centre_reference, p->dimension);
            REFUSE(" must hold %d output numbers in 0..%d (0: no reference followed)", p->dimension, p->outputs);
        }
    if (p->differentiator_extra_order != 0 && p->differentiator_extra_order != 1)
        REFUSE("differentiator_extra_order = %d must be 0 or 1", p->differentiator_extra_order);
    if (p->measurement < 0 || p->measurement > 2)
        REFUSE("measurement = %d must be 0 (derivatives supplied), 1 (outputs only) or 2 (all but the highest "
               "derivative)", p->measurement);
    if (p->measurement) {
        for (k = 0; k < m; k++)
            if (!p->lipschitz || !(p->lipschitz[k] > 0)) {
                put(&w, "lipschitz = ");
                if (p->lipschitz)
                    put_reals(&w, p->lipschitz, m);
                else
                    put(&w, "()");
                REFUSE(" must hold %d values > 0 with measurement = %d", m, p->measurement);
            }
        for (top = 0, k = 0; k < m; k++) {
            int r = p->relative_degrees[k], order = r - measured_orders(r, p->measurement);
            if (order > top) top = order;
        }
        top += p->differentiator_extra_order;
        if (top > MAX_ORDER) {
            put(&w, "relative_degrees = ");
            put_integers(&w, p->relative_degrees, m);
            REFUSE(": measurement = %d needs a differentiator of order %d, at most %d", p->measurement, top,
                   MAX_ORDER);
        }
    }
    {   /* the per-output options (0 or NULL: off), each m values >= 0 */
        const struct { const char *name; const double *values; const char *unit; } options[] = {
            {"output_filter", p->output_filter, "1/s"}, {"output_lead", p->output_lead, "s"},
            {"blend_rate", p->blend_rate, "1/s"}};
        for (j = 0; j < (int)(sizeof options / sizeof options[0]); j++)
            for (k = 0; options[j].values && k < m; k++)
                if (!(options[j].values[k] >= 0)) {
                    put(&w, "%s = ", options[j].name);
                    put_reals(&w, options[j].values, m);
                    REFUSE(" must hold %d values >= 0 [%s]", m, options[j].unit);
                }
    }
    if (p->protection_gain != 0.0 && !(p->protection_gain > 0 && p->protection_limit > 0 && 1 <= p->protected_output
                                       && p->protected_output <= m && 1 <= p->protected_input
                                       && p->protected_input <= p->dimension)) {
        put(&w, "protection_gain = ");
        put_real(&w, p->protection_gain);
        put(&w, " needs protection_gain > 0, protection_limit > 0 (is ");
        put_real(&w, p->protection_limit);
        REFUSE("), protected_output in 1..%d (is %d) and protected_input in 1..%d (is %d)", m, p->protected_output,
               p->dimension, p->protected_input);
    }
    for (k = 0; k < p->dimension; k++)
        if (!(p->network_scale[k] > 0)) {
            put(&w, "network_scale = ");
            put_reals(&w, p->network_scale, p->dimension);
            REFUSE(" must be > 0");
        }
    if (p->hysteresis_initial != 1 && p->hysteresis_initial != -1)
        REFUSE("hysteresis_initial = %d must be +1 or -1", p->hysteresis_initial);
    bound = 2 * (p->delta_mu + p->eps_mu) + p->Delta;
    if (!(p->b > bound)) {
        put(&w, "b = ");
        put_real(&w, p->b);
        REFUSE(" must exceed 2 (delta_mu + eps_mu) + Delta = %.6g", bound);
    }
#undef REFUSE
    return 0;
}

/* -- creation ------------------------------------------------------------------------------------------- */
static long grid_size(const int *nodes, int dimension) {
    long size = 1;
    int k;
    for (k = 0; k < dimension && size <= MAX_GAUSSIANS; k++) size *= nodes[k];
    return size;
}

/* GaussianBasis.__init__: the centres on the grid of np.linspace(-1, 1, n) per dimension (0 for one node) */
static int basis_make(basis *g, const int *nodes, int dimension, double width) {
    int j, k;
    g->size = (int)grid_size(nodes, dimension);
    g->gain = PI * pow(width, 2.0);
    g->centres = malloc(sizeof(double) * (size_t)g->size * (size_t)dimension);
    if (!g->centres) return 1;
    for (j = 0; j < g->size; j++) {
        int rest = j;
        for (k = dimension - 1; k >= 0; k--) {
            int n = nodes[k], at = rest % n;
            double step = 2.0 / (double)(n - 1);
            rest /= n;
            /* linspace: k step + start, its last point the stop itself */
            g->centres[(size_t)j * (size_t)dimension + (size_t)k] =
                n == 1 ? 0.0 : at == n - 1 ? 1.0 : (double)at * step + -1.0;
        }
    }
    return 0;
}

static double *reals(size_t n) { return calloc(n ? n : 1, sizeof(double)); }
static int *integers(size_t n) { return calloc(n ? n : 1, sizeof(int)); }

static void copy_reals(double *to, const double *from, int n, double otherwise) {
    int k;
    for (k = 0; k < n; k++) to[k] = from ? from[k] : otherwise;
}

void ctrl_free(ctrl_core *c) {
    if (!c) return;
    free(c->r); free(c->f_nodes); free(c->mu_nodes); free(c->centre_at_start); free(c->centre_reference);
    free(c->lambda); free(c->k_f); free(c->k_I); free(c->k_lin); free(c->k_layer); free(c->layer_filtered); free(c->layer_now); free(c->lipschitz); free(c->kappa); free(c->lead); free(c->filtered); free(c->blend_rate); free(c->blend); free(c->blended); free(c->blend_now);
    free(c->raw); free(c->cmin); free(c->cmax);
    free(c->crate); free(c->transform); free(c->nominal_centre); free(c->scale); free(c->weights); free(c->weight_at);
    free(c->measured_at); free(c->reference_at); free(c->n_measured); free(c->f.centres); free(c->mu.centres);
    free(c->centre); free(c->theta_f); free(c->theta_mu); free(c->previous); free(c->integral);
    free(c->previous_known); free(c->diff); free(c->innovation);
    free(c->errors); free(c->S); free(c->S_e); free(c->v); free(c->samples); free(c->g_f); free(c->g_mu);
    free(c->lS); free(c->lS_e); free(c->lv); free(c->z); free(c->d); free(c->measured);
    free(c->u); free(c->u_law); free(c->w); free(c->f_a); free(c->work); free(c->drift);
    free(c);
}

/* the time constant of the mean innovations [s] (parameters.INNOVATION_TIME) */
#define CTRL_INNOVATION_TIME 1.0

/* Phi in use (the Python core's _fit_boundary_layer): the design's Phi up to max_step, beyond it
 * Phi last_step / max_step, keeping the step over the layer's width the design verified (derivation, 14) */
static void fit_boundary_layer(ctrl_core *c) {
    double widening = c->last_step / c->max_step;
    int i;
    c->Phi = c->design_Phi * (widening > 1.0 ? widening : 1.0);
    if (c->widening) /* no narrower than G / omega_i, omega_i = (L_i / e_i)^(1/(n_i+1)) (section 12) */
        for (i = 0; i < c->m; i++)
            if (c->diff[i].order > 0) {
                double needed = c->layer_gain * pow(c->innovation[i] / c->diff[i].lipschitz,
                                                    1.0 / (c->diff[i].order + 1));
                if (needed > c->Phi) c->Phi = needed;
            }
}

/* surfaces.surface_weights: C(r-1, k) lambda^k, k = 0..r-1 */
static void surface_weights(double *w, int r, double lam) {
    int k;
    double comb = 1.0;  /* C(r-1, k), exact in a double for any r a controller has */
    for (k = 0; k < r; k++) {
        w[k] = comb * pow(lam, (double)k);
        comb = comb * (double)(r - 1 - k) / (double)(k + 1);
    }
}

/* math.comb, math.factorial, math.perm as doubles (exact: a controller's r is at most 8) */
static double binomial(int n, int k) {
    double value = 1.0;
    int j;
    for (j = 1; j <= k; j++) value = value * (double)(n - k + j) / (double)j;
    return value;
}

static double factorial_of(int n) {
    double value = 1.0;
    int j;
    for (j = 2; j <= n; j++) value *= (double)j;
    return value;
}

static double permutations(int n, int k) {
    double value = 1.0;
    int j;
    for (j = 0; j < k; j++) value *= (double)(n - j);
    return value;
}

ctrl_core *ctrl_new(const ctrl_parameters *p, char *message, size_t size) {
    ctrl_core *c;
    int m = p->outputs, dim, k, sum_w = 0, sum_ref = 0, f_size, mu_size, work;
    if (ctrl_check(p, message, size)) return NULL;
    dim = p->dimension;
    if (grid_size(p->f_nodes, dim) > MAX_GAUSSIANS || grid_size(p->mu_nodes, dim) > MAX_GAUSSIANS) {
        if (size) snprintf(message, size, "the networks' grids (f_nodes, mu_nodes) exceed %ld Gaussians",
                           MAX_GAUSSIANS);
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) goto out_of_memory;
    c->m = m;
    c->dim = dim;
    c->r = integers((size_t)m);
    c->f_nodes = integers((size_t)dim);
    c->mu_nodes = integers((size_t)dim);
    c->centre_at_start = integers((size_t)dim);
    c->centre_reference = integers((size_t)dim);
    c->weight_at = integers((size_t)m);
    c->measured_at = integers((size_t)m);
    c->reference_at = integers((size_t)m);
    c->n_measured = integers((size_t)m);
    if (!c->r || !c->f_nodes || !c->mu_nodes || !c->centre_at_start || !c->centre_reference || !c->weight_at
        || !c->measured_at || !c->reference_at || !c->n_measured)
        goto out_of_memory;
    for (k = 0; k < m; k++) {
        c->r[k] = p->relative_degrees[k];
        c->n_measured[k] = measured_orders(c->r[k], p->measurement);
        c->weight_at[k] = c->measured_at[k] = sum_w;
        c->reference_at[k] = sum_ref;
        sum_w += c->r[k];
        sum_ref += c->r[k] + 1;
    }
    c->sum_r = sum_w;
    for (k = 0; k < dim; k++) {
        c->f_nodes[k] = p->f_nodes[k];
        c->mu_nodes[k] = p->mu_nodes[k];
        c->centre_at_start[k] = p->centre_at_start ? p->centre_at_start[k] : 0;
        c->centre_reference[k] = p->centre_reference ? p->centre_reference[k] : 0;
    }
    c->lambda = reals((size_t)m);
    c->k_f = reals((size_t)m);
    c->k_I = reals((size_t)m);
    c->k_lin = reals((size_t)m);
    c->k_layer = reals((size_t)m);
    c->layer_filtered = reals((size_t)m);
    c->layer_now = reals((size_t)m);
    c->lipschitz = reals((size_t)m);
    c->kappa = reals((size_t)m);
    c->lead = reals((size_t)m);
    c->blend_rate = reals((size_t)m);
    c->filtered = reals((size_t)sum_w);
    c->cmin = reals((size_t)m);
    c->cmax = reals((size_t)m);
    c->crate = reals((size_t)m);
    c->transform = reals((size_t)m * (size_t)m);
    c->nominal_centre = reals((size_t)dim);
    c->scale = reals((size_t)dim);
    c->weights = reals((size_t)sum_w);
    if (!c->lambda || !c->k_f || !c->k_I || !c->k_lin || !c->k_layer || !c->layer_filtered || !c->layer_now || !c->lipschitz || !c->kappa || !c->lead || !c->blend_rate || !c->filtered || !c->cmin || !c->cmax
        || !c->crate || !c->transform
        || !c->nominal_centre || !c->scale || !c->weights)
        goto out_of_memory;
    copy_reals(c->lambda, p->bandwidths, m, 0.0);
    copy_reals(c->k_f, p->k_f, m, 0.0);
    copy_reals(c->k_I, p->k_I, m, 0.0);
    copy_reals(c->k_lin, p->k_lin, m, 0.0);
    copy_reals(c->k_layer, p->k_layer, m, 0.0);
    copy_reals(c->lipschitz, p->lipschitz, m, 0.0);
    copy_reals(c->kappa, p->output_filter, m, 0.0);
    copy_reals(c->lead, p->output_lead, m, 0.0);
    for (k = 0; k < m; k++) c->leading |= c->lead[k] > 0.0;
    copy_reals(c->blend_rate, p->blend_rate, m, 0.0);
    for (k = 0; k < m; k++) c->blending |= c->blend_rate[k] > 0.0;
    c->protected_input = p->protection_gain != 0.0 ? p->protected_input : 0;
    c->protected_output = p->protected_output;
    c->protection_limit = p->protection_limit;
    c->protection_gain = p->protection_gain;
    c->protection_lead = p->protection_lead;
    copy_reals(c->cmin, p->command_min, m, 0.0);
    copy_reals(c->cmax, p->command_max, m, 0.0);
    copy_reals(c->crate, p->command_rate, m, 0.0);
    copy_reals(c->transform, p->command_transform, m * m, 0.0);
    copy_reals(c->nominal_centre, p->network_centre, dim, 0.0);
    copy_reals(c->scale, p->network_scale, dim, 0.0);
    for (k = 0; k < m; k++) surface_weights(c->weights + c->weight_at[k], c->r[k], c->lambda[k]);
    c->integrating = 0;
    for (k = 0; k < m; k++)
        if (c->k_I[k] != 0.0) c->integrating = 1;  /* any(k_I) */
    c->linear = 0;
    for (k = 0; k < m; k++)
        if (c->k_lin[k] != 0.0) c->linear = 1;  /* any(k_lin) */
    c->in_layer = 0;
    for (k = 0; k < m; k++)
        if (c->k_layer[k] != 0.0) c->in_layer = 1;  /* any(k_layer) */
    c->layer_filter = p->layer_filter;
    c->has_range = p->command_min != NULL;
    c->has_rate = p->command_rate != NULL;
    c->has_transform = p->command_transform != NULL;
    c->k_pd = p->k_pd;
    c->sigma_v = p->sigma_v;
    c->sigma_f = p->sigma_f;
    c->sigma_mu = p->sigma_mu;
    c->delta_mu = p->delta_mu;
    c->Delta = p->Delta;
    c->b = p->b;
    c->design_Phi = p->Phi;
    c->k_mu = p->k_mu;
    c->mu_initial = p->mu_initial;
    c->max_step = p->max_step;
    c->measurement = p->measurement;
    for (k = 0; k < m; k++) c->filtering |= c->kappa[k] > 0.0 && p->measurement != 1;
    if (basis_make(&c->f, c->f_nodes, dim, p->f_width) || basis_make(&c->mu, c->mu_nodes, dim, p->mu_width))
        goto out_of_memory;
    f_size = c->f.size;
    mu_size = c->mu.size;
    /* work: the reversed errors of one output (r_i), or the drift and an estimate f^a (2 m) */
    for (work = 2 * m, k = 0; k < m; k++)
        if (c->r[k] > work) work = c->r[k];
    c->centre = reals((size_t)dim);
    c->theta_f = reals((size_t)m * (size_t)f_size);
    c->theta_mu = reals((size_t)mu_size);
    c->previous = reals((size_t)m);
    c->previous_known = integers((size_t)m);
    c->integral = reals((size_t)m);
    c->diff = calloc((size_t)m, sizeof(differentiator));
    c->errors = reals((size_t)sum_w);
    c->measured = reals((size_t)sum_w);
    c->raw = reals((size_t)sum_w);
    c->blend = reals((size_t)sum_w);
    c->blended = reals((size_t)work + 1);
    c->blend_now = reals(2 * (size_t)work);
    c->S = reals((size_t)m);
    c->S_e = reals((size_t)m);
    c->v = reals((size_t)m);
    c->samples = reals((size_t)m);
    c->lS = reals((size_t)m);
    c->lS_e = reals((size_t)m);
    c->lv = reals((size_t)m);
    c->g_f = reals((size_t)f_size);
    c->g_mu = reals((size_t)mu_size);
    c->z = reals((size_t)dim);
    c->d = reals((size_t)dim);
    c->u = reals((size_t)m);
    c->u_law = reals((size_t)m);
    c->w = reals((size_t)m);
    c->f_a = reals((size_t)m);
    c->work = reals((size_t)work);
    c->drift = reals(2 * (size_t)m);
    c->innovation = reals((size_t)m);
    if (!c->innovation || !c->centre || !c->theta_f || !c->theta_mu || !c->previous || !c->previous_known || !c->integral
        || !c->diff || !c->errors || !c->measured || !c->raw || !c->blend || !c->blended || !c->blend_now || !c->S || !c->S_e || !c->v || !c->samples || !c->lS
        || !c->lS_e || !c->lv || !c->g_f || !c->g_mu || !c->z || !c->d || !c->u || !c->u_law || !c->w || !c->f_a
        || !c->work || !c->drift)
        goto out_of_memory;
    copy_reals(c->centre, p->network_centre, dim, 0.0);
    c->hysteresis = p->hysteresis_initial;
    c->has_previous = 0;
    c->last_step = p->first_step;
    if (p->measurement)
        for (k = 0; k < m; k++) {
            c->diff[k].order = c->r[k] - c->n_measured[k] + p->differentiator_extra_order;
            c->diff[k].lipschitz = c->lipschitz[k];
            c->widening |= p->layer_gain != 0.0 && c->diff[k].order > 0;
        }
    c->layer_gain = p->layer_gain;
    fit_boundary_layer(c);
    if (size) message[0] = '\0';
    return c;
out_of_memory:
    ctrl_free(c);
    if (size) snprintf(message, size, "out of memory for the controller's core");
    return NULL;
}

const char *ctrl_message(const ctrl_core *c) { return c->message; }
int ctrl_outputs_count(const ctrl_core *c) { return c->m; }
int ctrl_network_inputs(const ctrl_core *c) { return c->dim; }
int ctrl_f_size(const ctrl_core *c) { return c->f.size; }
int ctrl_mu_size(const ctrl_core *c) { return c->mu.size; }
int ctrl_output_count(const ctrl_core *c) { return 5 * c->m + 7; }

/* -- inputs --------------------------------------------------------------------------------------------- */
/* controller._check_finite: 0, or 1 with "input NAME[k] = VALUE is not finite" */
static int check_finite(ctrl_core *c, const char *name, int channel, const double *values, int n) {
    int k;
    for (k = 0; k < n; k++)
        if (!isfinite(values[k])) {
            writer w;
            w.text = c->message;
            w.size = sizeof c->message;
            w.used = 0;
            put(&w, "input %s", name);
            if (channel >= 0) put(&w, "%d", channel + 1);
            put(&w, "[%d] = ", k);
            put_real(&w, values[k]);
            put(&w, " is not finite");
            return 1;
        }
    return 0;
}

int ctrl_start_at(ctrl_core *c, const double *network, const double *positions, const int *known) {
    int k;
    if (check_finite(c, "network_input", -1, network, c->dim)) return 1;
    for (k = 0; k < c->dim; k++) c->centre[k] = c->centre_at_start[k] ? network[k] : c->nominal_centre[k];
    if (positions) {
        c->has_previous = 1;
        for (k = 0; k < c->m; k++) {
            c->previous_known[k] = known ? known[k] != 0 : 1;
            c->previous[k] = c->previous_known[k] ? positions[k] : 0.0;
        }
    }
    return 0;
}

/* GaussianBasis.at_normalised: exp(-gain fsum((xi_j - z)^2)) */
static void basis_at(const basis *g, const double *z, int dim, double *out, double *d) {
    int j, k;
    for (j = 0; j < g->size; j++) {
        const double *centre = g->centres + (size_t)j * (size_t)dim;
        for (k = 0; k < dim; k++) d[k] = centre[k] - z[k];
        out[j] = exp(-g->gain * dot(d, d, dim));
    }
}

/* switching.sliding_direction: S / size, 0 at S = 0 */
static void sliding_direction(const double *S, double size, double *S_e, int m) {
    int k;
    for (k = 0; k < m; k++) S_e[k] = size > 0.0 ? S[k] / size : 0.0;
}

/* surfaces.blend_coefficients: c_0..c_(r-1) of p(t) = exp(-a t) sum_j c_j t^j with p^(n)(0) = initial[n],
 * p^(n)(0) = sum_(j<=n) C(n, j) (-a)^(n-j) j! c_j solved in order; Python's sum (left to right from 0) */
static void blend_coefficients(const double *initial, int r, double a, double *c) {
    int n, j;
    for (n = 0; n < r; n++) {
        double known = 0.0;
        for (j = 0; j < n; j++)
            known += binomial(n, j) * pow(-a, (double)(n - j)) * factorial_of(j) * c[j];
        c[n] = (initial[n] - known) / factorial_of(n);
    }
}

/* surfaces.blend_derivatives: p, p', ..., p^(r) at t (r + 1 values) by Leibniz's rule on exp(-a t) q(t), q the
 * r values of q, q', ..., q^(r-1) */
static void blend_derivatives(const double *c, int r, double a, double t, double *q, double *p) {
    double decay = exp(-a * t);
    int n, j, k;
    for (j = 0; j < r; j++) {
        q[j] = 0.0;
        for (k = j; k < r; k++) q[j] += c[k] * permutations(k, j) * pow(t, (double)(k - j));
    }
    for (n = 0; n <= r; n++) {
        double sum = 0.0;
        for (j = 0; j <= (n < r - 1 ? n : r - 1); j++)
            sum += binomial(n, j) * pow(-a, (double)(n - j)) * q[j];
        p[n] = decay * sum;
    }
}

int ctrl_input_terms(ctrl_core *c, const double *measured, const double *references, const double *network) {
    int i, k, m = c->m;
    const double *outputs = measured;
    if (c->measurement) {
        /* measured_derivatives: the measured orders y .. y^(n-1), then the differentiator's estimates of the
         * derivatives of y^(n-1) (0 before its first sample) */
        for (i = 0; i < m; i++)
            if (check_finite(c, "y", i, measured + c->measured_at[i], c->n_measured[i]))
                return 1;
        for (i = 0; i < m; i++) {
            double *y = c->measured + c->measured_at[i];
            const differentiator *d = &c->diff[i];
            int n = c->n_measured[i];
            for (k = 0; k < n; k++) y[k] = measured[c->measured_at[i] + k];
            for (k = n; k < c->r[i]; k++) y[k] = d->order > 0 && d->started ? d->z[k - n + 1] : 0.0;
        }
        outputs = c->measured;
    }
    if (c->leading) {
        /* y^(k) + tau y^(k+1), each measured order led by the measured order above it (in place, upwards:
         * y^(k+1) is still as taken in); the differentiators' estimates lead nothing, and the highest measured
         * order, which they differentiate, is taken as measured */
        if (outputs != c->measured) memcpy(c->measured, outputs, sizeof(double) * (size_t)c->sum_r);
        for (i = 0; i < m; i++) {
            double *y = c->measured + c->measured_at[i];
            for (k = 0; c->lead[i] > 0.0 && k + 1 < c->n_measured[i]; k++) y[k] = y[k] + c->lead[i] * y[k + 1];
        }
        outputs = c->measured;
    }
    /* what the filters and the differentiators take in over the step: the measured orders as measured and the
     * differentiators' estimates above them */
    memcpy(c->raw, outputs, sizeof(double) * (size_t)c->sum_r);
    if (c->filtering) {
        /* _surfaces: y_i -> y^_i once the filters have a step (the measurement, which they take in next,
         * checked first), the derivatives as supplied or estimated */
        if (c->filtered_started) {
            for (i = 0; i < m; i++)
                if (check_finite(c, "y", i, c->raw + c->measured_at[i], orders_below_highest(c->r[i]))) return 1;
            memcpy(c->measured, c->raw, sizeof(double) * (size_t)c->sum_r);
            for (i = 0; i < m; i++)
                for (k = 0; c->kappa[i] > 0.0 && k < orders_below_highest(c->r[i]); k++)
                    c->measured[c->measured_at[i] + k] = c->filtered[c->measured_at[i] + k];
            outputs = c->measured;
        }
    }
    for (i = 0; i < m; i++) {
        if (check_finite(c, "y", i, outputs + c->measured_at[i], c->r[i])) return 1;
        if (check_finite(c, "y_d", i, references + c->reference_at[i], c->r[i] + 1)) return 1;
    }
    if (check_finite(c, "network_input", -1, network, c->dim)) return 1;
    for (i = 0; i < m; i++) {
        int r = c->r[i];
        const double *y = outputs + c->measured_at[i], *yd = references + c->reference_at[i];
        const double *w = c->weights + c->weight_at[i];
        double *e = c->errors + c->measured_at[i], *reversed = c->work, top = yd[r];
        for (k = 0; k < r; k++) e[k] = y[k] - yd[k];
        /* S = dot(weights, errors[::-1]); v = -y_d^(r) + dot(weights[1:], errors[:0:-1]); with a blend on e - p
         * and y_d^(r) + p^(r) (docs/derivation.md, section 15) */
        for (k = 0; k < r; k++) reversed[k] = e[r - 1 - k];
        if (c->blending && c->blend_rate[i] > 0.0) {
            const double *coefficients = c->blend + c->weight_at[i];
            if (!c->blend_started) {  /* before the first step: the blend through the present errors */
                blend_coefficients(e, r, c->blend_rate[i], c->blend_now);
                coefficients = c->blend_now;
            }
            blend_derivatives(coefficients, r, c->blend_rate[i], c->elapsed, c->blend_now + r, c->blended);
            if (!c->blend_started)  /* p^(k) = e^(k), k < r, exactly: S = 0 exactly, as the Python core's */
                memcpy(c->blended, e, sizeof(double) * (size_t)r);
            for (k = 0; k < r; k++) reversed[k] = e[r - 1 - k] - c->blended[r - 1 - k];
            top = top + c->blended[r];
        }
        c->S[i] = dot(w, reversed, r);
        c->v[i] = -top + dot(w + 1, reversed, r - 1);
    }
    c->excess = 0.0;
    if (c->protected_input) {
        /* S_i + k dz(x + tau x'), v_i + k d/dt dz by backward differences over the last step, both 0 before the
         * first (section 16) */
        double x = network[c->protected_input - 1], limit = c->protection_limit;
        double slope = c->has_previous_excess ? (x - c->previous_protected) / c->last_step : 0.0;
        double led = x + c->protection_lead * slope, low = led < -limit ? -limit : led;
        int i_ = c->protected_output - 1;
        double rate;
        c->protected_now = x;
        c->excess = led - (limit < low ? limit : low);
        rate = c->has_previous_excess ? (c->excess - c->previous_excess) / c->last_step : 0.0;
        c->S[i_] = c->S[i_] + c->protection_gain * c->excess;
        c->v[i_] = c->v[i_] + c->protection_gain * rate;
    }
    /* _normalised: an input marked in centre_reference centres on its output's reference y_d,i now */
    for (k = 0; k < c->dim; k++) {
        int followed = c->centre_reference[k];
        double centre = followed ? references[c->reference_at[followed - 1]] : c->centre[k];
        c->z[k] = (network[k] - centre) / c->scale[k];
    }
    c->S_norm = norm(c->S, m);
    sliding_direction(c->S, c->S_norm, c->S_e, m);
    c->v_norm = norm(c->v, m);
    basis_at(&c->f, c->z, c->dim, c->g_f, c->d);
    basis_at(&c->mu, c->z, c->dim, c->g_mu, c->d);
    for (i = 0; i < m; i++) c->samples[i] = c->raw[c->measured_at[i] + c->n_measured[i] - 1];
    c->terms_valid = 1;
    c->signals_valid = 0;
    return 0;
}

/* -- the law -------------------------------------------------------------------------------------------- */
/* switching.rho_switch */
static double rho_switch(const ctrl_core *c, double mu_a) {
    double ramp = (c->b - c->delta_mu - fabs(mu_a)) / c->Delta;
    return ramp <= 0.0 ? 0.0 : ramp >= 1.0 ? 1.0 : ramp;
}

/* control_law.control_effort with compensated_gain, on the law's terms: u_bar; mu_c in *mu_c if not NULL */
static double effort(const ctrl_core *c, const double *f_a, double mu_a, int sign, double *mu_c_out, double *drift) {
    int k, m = c->m;
    double mu_c = mu_a + c->delta_mu * (double)sign, numerator;
    for (k = 0; k < m; k++) drift[k] = f_a[k] + c->lv[k];
    numerator = dot(c->lS_e, drift, m) + c->k_pd * c->lS_norm + c->sigma_v * c->lv_norm + c->sigma_f * norm(f_a, m);
    if (mu_c_out) *mu_c_out = mu_c;
    return -numerator / mu_c;
}

/* controller.limited: the actuators' range, then the rate from the previous command */
static void limited(const ctrl_core *c, const double *u_law, double *u) {
    int j;
    for (j = 0; j < c->m; j++) {
        double value = u_law[j];
        if (c->has_range) {
            /* min(max_j, max(min_j, value)) with Python's min/max: the first argument unless the other wins */
            value = value > c->cmin[j] ? value : c->cmin[j];
            value = value < c->cmax[j] ? value : c->cmax[j];
        }
        if (c->has_rate && c->crate[j] > 0.0 && c->has_previous && c->previous_known[j]) {
            double reach = c->crate[j] * c->last_step, low = c->previous[j] - reach, high = c->previous[j] + reach;
            value = low > value ? low : value;   /* max(value, low) */
            value = high < value ? high : value; /* min(., high) */
        }
        u[j] = value;
    }
}

int ctrl_law(ctrl_core *c) {
    int k, m = c->m;
    double scale;
    if (!c->terms_valid) {
        snprintf(c->message, sizeof c->message, "the law needs the terms of valid inputs");
        return 1;
    }
    /* _law_terms: sigma = S + k_I int S dt, v + k_I S with the integral option; then, with a command transform,
     * both mixed by T^T (each entry correctly rounded, reductions.matvec over T's columns) */
    if (c->integrating || c->has_transform) {
        for (k = 0; k < m; k++) {
            c->lS[k] = c->integrating ? c->S[k] + c->k_I[k] * c->integral[k] : c->S[k];
            c->lv[k] = c->integrating ? c->v[k] + c->k_I[k] * c->S[k] : c->v[k];
        }
        if (c->has_transform) {
            memcpy(c->w, c->lS, sizeof(double) * (size_t)m);
            for (k = 0; k < m; k++) c->lS[k] = column_dot(c->transform, k, c->w, m);
            memcpy(c->w, c->lv, sizeof(double) * (size_t)m);
            for (k = 0; k < m; k++) c->lv[k] = column_dot(c->transform, k, c->w, m);
        }
        c->lS_norm = norm(c->lS, m);
        sliding_direction(c->lS, c->lS_norm, c->lS_e, m);
        c->lv_norm = norm(c->lv, m);
    } else {
        memcpy(c->lS, c->S, sizeof(double) * (size_t)m);
        memcpy(c->lS_e, c->S_e, sizeof(double) * (size_t)m);
        memcpy(c->lv, c->v, sizeof(double) * (size_t)m);
        c->lS_norm = c->S_norm;
        c->lv_norm = c->v_norm;
    }
    /* _estimates: f^a = theta_f g_f (each row correctly rounded), mu^a = mu_initial + theta_mu . g_mu */
    for (k = 0; k < m; k++) c->f_a[k] = dot(c->theta_f + (size_t)k * (size_t)c->f.size, c->g_f, c->f.size);
    c->mu_a = c->mu_initial + dot(c->theta_mu, c->g_mu, c->mu.size);
    /* HysteresisSign.peek */
    c->sign = c->mu_a > c->delta_mu / 2 ? 1 : c->mu_a < -c->delta_mu / 2 ? -1 : c->hysteresis;
    c->u_bar = effort(c, c->f_a, c->mu_a, c->sign, &c->mu_c, c->work);
    c->rho = rho_switch(c, c->mu_a);
    /* control: u = u_bar S_1, S_1 = S / max(||S||, Phi) */
    scale = c->lS_norm > c->Phi ? c->lS_norm : c->Phi;
    for (k = 0; k < m; k++) c->u_law[k] = c->u_bar * (c->lS[k] / scale);
    if (c->linear)  /* control_law.linear_feedback: u_i - k_lin,i S_i / b (section 17) */
        for (k = 0; k < m; k++) c->u_law[k] = c->u_law[k] - c->k_lin[k] * c->lS[k] / c->b;
    if (c->in_layer) {  /* AdaptiveSlidingController._layer_filtered, control_law.layer_feedback (section 18) */
        if (!c->has_layer_filtered)
            memcpy(c->layer_now, c->lS, sizeof(double) * (size_t)m);
        else {
            double a = c->last_step / (c->layer_filter + c->last_step);
            for (k = 0; k < m; k++)
                c->layer_now[k] = c->layer_filtered[k] + a * (c->lS[k] - c->layer_filtered[k]);
        }
        if (c->lS_norm < c->Phi) {
            double weight = c->k_pd * (1.0 - c->lS_norm / c->Phi) / c->mu_c;
            for (k = 0; k < m; k++) c->u_law[k] = c->u_law[k] - c->k_layer[k] * weight * c->layer_now[k];
        }
    }
    if (c->has_transform) {  /* u = T w, each row correctly rounded (reductions.matvec) */
        memcpy(c->w, c->u_law, sizeof(double) * (size_t)m);
        for (k = 0; k < m; k++) c->u_law[k] = dot(c->transform + (size_t)k * (size_t)m, c->w, m);
    }
    limited(c, c->u_law, c->u);
    c->limited = 0;
    for (k = 0; k < m; k++)
        if (c->u[k] != c->u_law[k]) c->limited = 1;
    c->signals_valid = 1;
    return 0;
}

int ctrl_evaluate(ctrl_core *c, const double *measured, const double *references, const double *network) {
    return ctrl_input_terms(c, measured, references, network) || ctrl_law(c);
}

void ctrl_outputs(const ctrl_core *c, double *out) {
    int k, m = c->m, at = 0;
    for (k = 0; k < m; k++) out[at++] = c->u[k];
    for (k = 0; k < m; k++) out[at++] = c->errors[c->measured_at[k]];
    for (k = 0; k < m; k++) out[at++] = c->lS[k];
    out[at++] = c->lS_norm;
    for (k = 0; k < m; k++) out[at++] = c->lv[k];
    for (k = 0; k < m; k++) out[at++] = c->f_a[k];
    out[at++] = c->mu_a;
    out[at++] = c->mu_c;
    out[at++] = (double)c->sign;
    out[at++] = c->rho;
    out[at++] = c->u_bar;
    out[at] = (double)c->limited;
}

/* -- adaptation ----------------------------------------------------------------------------------------- */
/* differentiator.taylor_step, into d->next, then z = next */
static void differentiator_step(differentiator *d, double sample, double tau) {
    int n = d->order, i, j;
    double powers[MAX_ORDER + 1], terms[MAX_ORDER + 1], error, factorial = 1.0;
    const double *gains = GAINS[n];
    if (!d->started) {  /* start(sample): a signal at rest */
        d->z[0] = sample;
        for (i = 1; i <= n; i++) d->z[i] = 0.0;
        d->started = 1;
    }
    error = d->z[0] - sample;
    for (j = 0; j <= n; j++) {
        if (j) factorial *= (double)j;
        powers[j] = pow(tau, (double)j) / factorial;
    }
    for (i = 0; i <= n; i++) {
        double exponent = (double)(n - i) / (double)(n + 1), power, correction;
        for (j = 1; j <= n - i; j++) terms[j - 1] = powers[j] * d->z[i + j];
        /* signed_power(error, a) = copysign(|error|^a, error), 0 at 0; Python's x ** 0.0 is 1.0 */
        power = error != 0.0 ? copysign(exponent == 0.0 ? 1.0 : pow(fabs(error), exponent), error) : 0.0;
        correction = tau * gains[n - i] * pow(d->lipschitz, (double)(i + 1) / (double)(n + 1)) * power;
        d->next[i] = d->z[i] - correction + ctrl_fsum(terms, (size_t)(n - i));
    }
    memcpy(d->z, d->next, sizeof(double) * (size_t)(n + 1));
}

/* adaptation.mu_weight_factor */
static double mu_factor(const ctrl_core *c, double u_bar, double rho) {
    return c->k_mu * c->lS_norm * (u_bar + rho * c->sigma_mu * fabs(u_bar));
}

/* the rate of s at time t into the step (controller.advance's rate) */
static double rate(ctrl_core *c, double t, double s, const double *f_drift, double G_mu) {
    int k, m = c->m;
    double *f_a = c->work + m, mu_a = c->mu_a + s * G_mu, u_bar;
    for (k = 0; k < m; k++) f_a[k] = c->f_a[k] + t * f_drift[k];
    u_bar = effort(c, f_a, mu_a, c->sign, NULL, c->work);
    return mu_factor(c, u_bar, rho_switch(c, mu_a));
}

/* _filter_step: per filtered output and order i < n = orders_below_highest(r): y^_i(k+1) = y^_i(k) +
 * sum_(j=1)^(r-1-i) dt^j/j! y^(i+j)(k) + kappa dt (y^(i)(k) - y^_i(k)), y^ starting at the first sample; an
 * output without a filter keeps its samples (unused) */
static void filter_step(ctrl_core *c, double dt) {
    fsum_acc taylor;
    int i, j, k;
    for (i = 0; i < c->m; i++) {
        const double *y = c->raw + c->measured_at[i];
        double *y_hat = c->filtered + c->measured_at[i];
        for (k = 0; k < orders_below_highest(c->r[i]); k++) {
            double previous = c->filtered_started ? y_hat[k] : y[k], factorial = 1.0;
            fsum_start(&taylor);
            for (j = 1; j < c->r[i] - k; j++) {
                factorial *= (double)j;  /* j! exactly, as math.factorial's int converted */
                fsum_add(&taylor, pow(dt, (double)j) / factorial * y[k + j]);
            }
            y_hat[k] = c->kappa[i] > 0.0 ? previous + fsum_result(&taylor) + c->kappa[i] * dt * (y[k] - previous)
                                         : y[k];
        }
    }
    c->filtered_started = 1;
}

int ctrl_advance(ctrl_core *c, double dt, int adapt) {
    int i, j, m = c->m, f_size = c->f.size;
    double G_f, G_mu, half, k1, k2, k3, k4, s, *f_drift, Phi;
    if (!c->signals_valid) {
        snprintf(c->message, sizeof c->message, "advance needs the law evaluated at the step's inputs");
        return 1;
    }
    c->hysteresis = c->sign;
    if (c->blending && !c->blend_started) {  /* the blend starts at the first step's errors */
        for (i = 0; i < m; i++)
            blend_coefficients(c->errors + c->measured_at[i], c->r[i], c->blend_rate[i], c->blend + c->weight_at[i]);
        c->blend_started = 1;
    }
    c->elapsed += dt;
    c->previous_excess = c->excess;
    c->previous_protected = c->protected_now;
    c->has_previous_excess = 1;
    if (c->in_layer) {
        memcpy(c->layer_filtered, c->layer_now, sizeof(double) * (size_t)m);
        c->has_layer_filtered = 1;
    }
    memcpy(c->previous, c->u, sizeof(double) * (size_t)m);
    for (j = 0; j < m; j++) c->previous_known[j] = 1;
    c->has_previous = 1;
    if (c->widening) { /* the innovation of the sample of t_k against the estimate carried to t_k */
        double decay = exp(-dt / CTRL_INNOVATION_TIME);
        for (i = 0; i < m; i++)
            if (c->diff[i].order > 0 && c->diff[i].started)
                c->innovation[i] = decay * c->innovation[i] + (1.0 - decay) * fabs(c->samples[i] - c->diff[i].z[0]);
    }
    for (i = 0; i < m; i++)
        if (c->measurement && c->diff[i].order > 0) differentiator_step(&c->diff[i], c->samples[i], dt);
    if (c->filtering) filter_step(c, dt);
    if (c->integrating && !c->limited)
        for (i = 0; i < m; i++) c->integral[i] = c->integral[i] + dt * c->S[i];
    c->signals_valid = 0;  /* the weights and memories changed: the outputs at the same inputs change */
    Phi = c->Phi;  /* this step's boundary layer; the next step's fits dt */
    c->last_step = dt;
    fit_boundary_layer(c);
    if (c->lS_norm <= Phi || c->limited || !adapt) return 0;  /* dead zone, or limited: frozen */
    G_f = dot(c->g_f, c->g_f, f_size);
    G_mu = dot(c->g_mu, c->g_mu, c->mu.size);
    f_drift = c->drift;  /* d f^a_i / dt, then the factors k_f,i S_i */
    for (i = 0; i < m; i++) {
        f_drift[m + i] = c->k_f[i] * c->lS[i];     /* f_weight_factor */
        f_drift[i] = f_drift[m + i] * G_f;          /* d f^a_i / dt */
    }
    half = 0.5 * dt;
    k1 = mu_factor(c, c->u_bar, c->rho);
    k2 = rate(c, half, half * k1, f_drift, G_mu);
    k3 = rate(c, half, half * k2, f_drift, G_mu);
    k4 = rate(c, dt, dt * k3, f_drift, G_mu);
    s = dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4);
    for (i = 0; i < m; i++) {
        double *row = c->theta_f + (size_t)i * (size_t)f_size, factor = f_drift[m + i];
        for (j = 0; j < f_size; j++) row[j] = row[j] + dt * factor * c->g_f[j];
    }
    for (j = 0; j < c->mu.size; j++) c->theta_mu[j] = c->theta_mu[j] + s * c->g_mu[j];
    return 0;
}

/* -- state ---------------------------------------------------------------------------------------------- */
/* layout: theta_f (m N_f), theta_mu (N_mu), sgn_h, centre (dim), previous: set, then per command (known,
 * value), last_step, integral (m), per output with a differentiator: started, z_0..z_n, mean innovation; when filtering:
 * started, y^ (sum r, per output at its measurements); when blending: elapsed, started, the coefficients
 * (sum r); when protecting: the previous excess's flag and value, the previous protected input; with the in-layer
 * feedback: its flag and S~ (m) */
size_t ctrl_state_size(const ctrl_core *c) {
    size_t size = (size_t)c->m * (size_t)c->f.size + (size_t)c->mu.size + 1 + (size_t)c->dim + 1
                  + 2 * (size_t)c->m + 1 + (size_t)c->m;
    int i;
    for (i = 0; i < c->m; i++)
        if (c->measurement && c->diff[i].order > 0) size += 1 + (size_t)c->diff[i].order + 1 + 1;
    if (c->filtering) size += 1 + (size_t)c->sum_r;
    if (c->blending) size += 2 + (size_t)c->sum_r;
    if (c->protected_input) size += 3;
    if (c->in_layer) size += 1 + (size_t)c->m;
    return size;
}

void ctrl_get_state(const ctrl_core *c, double *state) {
    size_t at = 0, n = (size_t)c->m * (size_t)c->f.size;
    int i, k;
    memcpy(state + at, c->theta_f, sizeof(double) * n);
    at += n;
    memcpy(state + at, c->theta_mu, sizeof(double) * (size_t)c->mu.size);
    at += (size_t)c->mu.size;
    state[at++] = (double)c->hysteresis;
    for (k = 0; k < c->dim; k++) state[at++] = c->centre[k];
    state[at++] = (double)c->has_previous;
    for (k = 0; k < c->m; k++) {
        state[at++] = (double)c->previous_known[k];
        state[at++] = c->previous[k];
    }
    state[at++] = c->last_step;
    for (k = 0; k < c->m; k++) state[at++] = c->integral[k];
    for (i = 0; i < c->m; i++)
        if (c->measurement && c->diff[i].order > 0) {
            state[at++] = (double)c->diff[i].started;
            for (k = 0; k <= c->diff[i].order; k++) state[at++] = c->diff[i].z[k];
            state[at++] = c->innovation[i];
        }
    if (c->filtering) {
        state[at++] = (double)c->filtered_started;
        for (k = 0; k < c->sum_r; k++) state[at++] = c->filtered[k];
    }
    if (c->blending) {
        state[at++] = c->elapsed;
        state[at++] = (double)c->blend_started;
        for (k = 0; k < c->sum_r; k++) state[at++] = c->blend[k];
    }
    if (c->protected_input) {
        state[at++] = (double)c->has_previous_excess;
        state[at++] = c->previous_excess;
        state[at++] = c->previous_protected;
    }
    if (c->in_layer) {
        state[at++] = (double)c->has_layer_filtered;
        for (k = 0; k < c->m; k++) state[at++] = c->layer_filtered[k];
    }
}

static int is_flag(double x) { return x == 0.0 || x == 1.0; }

int ctrl_set_state(ctrl_core *c, const double *state) {
    size_t at, n = (size_t)c->m * (size_t)c->f.size, k;
    int i, j;
    /* check everything before changing anything: a refused state leaves the core as it was */
    at = n + (size_t)c->mu.size;
    if (state[at] != 1.0 && state[at] != -1.0) {
        snprintf(c->message, sizeof c->message, "state: hysteresis memory %g must be +1 or -1", state[at]);
        return 1;
    }
    at += 1 + (size_t)c->dim;
    for (k = 0; k < 1 + 2 * (size_t)c->m; k += k ? 2 : 1)
        if (!is_flag(state[at + k])) {
            snprintf(c->message, sizeof c->message, "state: flag %g of the previous command must be 0 or 1",
                     state[at + k]);
            return 1;
        }
    at += 1 + 2 * (size_t)c->m + 1 + (size_t)c->m;
    for (i = 0; i < c->m; i++)
        if (c->measurement && c->diff[i].order > 0) {
            if (!is_flag(state[at])) {
                snprintf(c->message, sizeof c->message, "state: differentiator flag %g must be 0 or 1", state[at]);
                return 1;
            }
            at += 1 + (size_t)c->diff[i].order + 1 + 1;
        }
    if (c->filtering && !is_flag(state[at])) {
        snprintf(c->message, sizeof c->message, "state: filter flag %g must be 0 or 1", state[at]);
        return 1;
    }
    at += c->filtering ? 1 + (size_t)c->sum_r : 0;
    if (c->blending && !is_flag(state[at + 1])) {
        snprintf(c->message, sizeof c->message, "state: blend flag %g must be 0 or 1", state[at + 1]);
        return 1;
    }
    at += c->blending ? 2 + (size_t)c->sum_r : 0;
    if (c->protected_input && !is_flag(state[at])) {
        snprintf(c->message, sizeof c->message, "state: protection flag %g must be 0 or 1", state[at]);
        return 1;
    }
    at += c->protected_input ? 3 : 0;
    if (c->in_layer && !is_flag(state[at])) {
        snprintf(c->message, sizeof c->message, "state: in-layer filter flag %g must be 0 or 1", state[at]);
        return 1;
    }
    at = 0;
    memcpy(c->theta_f, state + at, sizeof(double) * n);
    at += n;
    memcpy(c->theta_mu, state + at, sizeof(double) * (size_t)c->mu.size);
    at += (size_t)c->mu.size;
    c->hysteresis = state[at++] > 0 ? 1 : -1;
    for (j = 0; j < c->dim; j++) c->centre[j] = state[at++];
    c->has_previous = state[at++] != 0.0;
    for (j = 0; j < c->m; j++) {
        c->previous_known[j] = state[at++] != 0.0;
        c->previous[j] = state[at++];
    }
    c->last_step = state[at++];
    for (j = 0; j < c->m; j++) c->integral[j] = state[at++];
    for (i = 0; i < c->m; i++)
        if (c->measurement && c->diff[i].order > 0) {
            c->diff[i].started = state[at++] != 0.0;
            for (j = 0; j <= c->diff[i].order; j++) c->diff[i].z[j] = state[at++];
            c->innovation[i] = state[at++];
        }
    fit_boundary_layer(c);
    if (c->filtering) {
        c->filtered_started = state[at++] != 0.0;
        for (j = 0; j < c->sum_r; j++) c->filtered[j] = state[at++];
    }
    if (c->blending) {
        c->elapsed = state[at++];
        c->blend_started = state[at++] != 0.0;
        for (j = 0; j < c->sum_r; j++) c->blend[j] = state[at++];
    }
    if (c->protected_input) {
        c->has_previous_excess = state[at++] != 0.0;
        c->previous_excess = state[at++];
        c->previous_protected = state[at++];
    }
    if (c->in_layer) {
        c->has_layer_filtered = state[at++] != 0.0;
        for (j = 0; j < c->m; j++) c->layer_filtered[j] = state[at++];
    }
    c->terms_valid = c->signals_valid = 0;
    return 0;
}
