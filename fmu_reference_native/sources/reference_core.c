/* The reference commands (fmu_reference/commands.py) in C: the same formulas in the same operations and the same
 * order, with libm's pow, exp, sin and cos (those the Python core calls), so that every output equals the
 * Python core's to the bit. Comments name the Python lines each part follows. */
#include <math.h>
#include <stdio.h>
#include "model_repr.h"
#include "reference_core.h"

/* _horner: sum_k c_k x^(K-k), highest power first */
static double horner(const double *coefficients, int n, double x) {
    double value = 0.0;
    int k;
    for (k = 0; k < n; k++) value = value * x + coefficients[k];
    return value;
}

/* n! as a double: exact for n <= 22 (the Python core converts the exact integer, rounding once) */
static double factorial(int n) {
    double value = 1.0;
    int k;
    for (k = 2; k <= n; k++) value *= k;
    return value;
}

static double comb(int n, int k) { return factorial(n) / (factorial(k) * factorial(n - k)); }
static double perm(int n, int k) { return factorial(n) / factorial(n - k); }

/* SinusoidCommand.__post_init__ */
static void sinusoid(double offset, double amplitude, double frequency, int order, reference_sinusoid *s) {
    int k;
    s->offset = offset;
    s->amplitude = amplitude;
    s->frequency = frequency;
    s->order = order;
    for (k = 0; k <= order; k++) s->terms[k] = amplitude * pow(frequency, k) * (k % 4 < 2 ? 1.0 : -1.0);
}

/* PrefilteredStep.__post_init__ (the order is checked by the caller) */
static void prefiltered_step(double offset, double amplitude, double step_time, double bandwidth, int filter_order,
                             int order, reference_step *s) {
    double w = bandwidth, gain;
    int n = filter_order, p = filter_order - 1, i, j;
    s->offset = offset;
    s->amplitude = amplitude;
    s->step_time = step_time;
    s->bandwidth = bandwidth;
    s->filter_order = filter_order;
    s->order = order;
    gain = amplitude * pow(w, n) / factorial(p);
    for (j = 1; j <= order; j++) {
        for (i = 0; i <= p; i++) s->polynomials[j - 1][i] = 0.0;
        for (i = 0; i <= (j - 1 < p ? j - 1 : p); i++)
            s->polynomials[j - 1][i] = gain * comb(j - 1, i) * perm(p, i) * pow(-w, j - 1 - i);
    }
    for (i = 0; i < n; i++) s->series[i] = 1.0 / factorial(n - 1 - i);
}

/* ReferenceParameters.commands() */
int reference_commands(const reference_parameters *p, reference_step *velocity, reference_altitude *altitude,
                       char reason[REFERENCE_REASON]) {
    const char *names[] = {"V_0", "velocity_step", "velocity_step_time", "prefilter_bandwidth", "h_0",
                           "altitude_amplitude", "altitude_frequency", "altitude_step", "altitude_step_time",
                           "altitude_prefilter_bandwidth"};
    const double values[] = {p->V_0, p->velocity_step, p->velocity_step_time, p->prefilter_bandwidth, p->h_0,
                             p->altitude_amplitude, p->altitude_frequency, p->altitude_step, p->altitude_step_time,
                             p->altitude_prefilter_bandwidth};
    /* each step's prefilter: its bandwidth, its order, the derivatives its command needs (the Python loop's) */
    const char *bandwidth_names[] = {"prefilter_bandwidth", "altitude_prefilter_bandwidth"};
    const char *order_names[] = {"prefilter_order", "altitude_prefilter_order"};
    const double bandwidths[] = {p->prefilter_bandwidth, p->altitude_prefilter_bandwidth};
    const int orders[] = {(int)p->prefilter_order, (int)p->altitude_prefilter_order};
    const int needed[] = {REFERENCE_VELOCITY_ORDER, REFERENCE_ALTITUDE_ORDER};
    char text[32];
    int k;
    for (k = 0; k < (int)(sizeof values / sizeof values[0]); k++) {
        if (!isfinite(values[k])) {
            model_repr(values[k], text);
            snprintf(reason, REFERENCE_REASON, "%s = %s is not finite", names[k], text);
            return -1;
        }
    }
    for (k = 0; k < 2; k++) {
        if (!(bandwidths[k] > 0)) {
            model_repr(bandwidths[k], text);
            snprintf(reason, REFERENCE_REASON, "%s = %s must be > 0", bandwidth_names[k], text);
            return -1;
        }
        if (!(orders[k] >= needed[k])) {
            snprintf(reason, REFERENCE_REASON, "%s = %d must be >= %d (the command's derivatives up to order %d)",
                     order_names[k], orders[k], needed[k], needed[k]);
            return -1;
        }
        if (orders[k] > REFERENCE_MAX_FILTER_ORDER) {  /* the one refusal the Python core does not have */
            snprintf(reason, REFERENCE_REASON, "%s = %d: the native reference generator takes at most %d",
                     order_names[k], orders[k], REFERENCE_MAX_FILTER_ORDER);
            return -1;
        }
    }
    prefiltered_step(p->V_0, p->velocity_step, p->velocity_step_time, p->prefilter_bandwidth, orders[0],
                     REFERENCE_VELOCITY_ORDER, velocity);
    sinusoid(p->h_0, p->altitude_amplitude, p->altitude_frequency, REFERENCE_ALTITUDE_ORDER, &altitude->sinusoid);
    /* the step adds to the sinusoid's h_0 + A sin(w t): an offset of 0 */
    prefiltered_step(0.0, p->altitude_step, p->altitude_step_time, p->altitude_prefilter_bandwidth, orders[1],
                     REFERENCE_ALTITUDE_ORDER, &altitude->step);
    return 0;
}

/* SinusoidCommand.derivatives */
static void sinusoid_derivatives(const reference_sinusoid *s, double t, double *values) {
    double phase = s->frequency * t, sin_cos[2];
    int k;
    sin_cos[0] = sin(phase);
    sin_cos[1] = cos(phase);
    for (k = 0; k <= s->order; k++) values[k] = s->terms[k] * sin_cos[k % 2];
    values[0] += s->offset;
}

/* PrefilteredStep.derivatives */
void reference_step_derivatives(const reference_step *s, double t, double *values) {
    double tau = t - s->step_time, decay;
    int j;
    if (tau < 0.0) {
        values[0] = s->offset;
        for (j = 1; j <= s->order; j++) values[j] = 0.0;
        return;
    }
    decay = exp(-s->bandwidth * tau);
    values[0] = s->offset + s->amplitude * (1.0 - decay * horner(s->series, s->filter_order, s->bandwidth * tau));
    for (j = 1; j <= s->order; j++) values[j] = decay * horner(s->polynomials[j - 1], s->filter_order, tau);
}

/* CommandSum.derivatives: the sinusoid's, then the step's added */
void reference_altitude_derivatives(const reference_altitude *a, double t, double *values) {
    double step[REFERENCE_ALTITUDE_ORDER + 1];
    int k;
    sinusoid_derivatives(&a->sinusoid, t, values);
    reference_step_derivatives(&a->step, t, step);
    for (k = 0; k <= a->step.order; k++) values[k] += step[k];
}
