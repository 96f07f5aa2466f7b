/* fmu_reference/signals.py's values in C: the same operations in the same order, with libm's exp, sin and cos (those
 * the Python core calls), on the Python core's coefficients, so that every output equals the Python core's (compiled
 * without fused multiply-adds: -ffp-contract=off). Comments name the Python each part follows. */
#include <math.h>
#include "signals_core.h"

/* commands._horner: sum_k c_k x^(K-k), highest power first */
static double horner(const double *coefficients, int n, double x) {
    double value = 0.0;
    int k;
    for (k = 0; k < n; k++) value = value * x + coefficients[k];
    return value;
}

/* FilteredInput.values, added into values[0 .. derivatives] (Channel.values) */
static void add_filtered(const signals_term *s, double t, int derivatives, double *values) {
    double tau = t - s->time, decay, x, found[SIGNALS_MAX_DERIVATIVES + 2];
    int n = s->order, k = 0, j;
    if (tau < 0.0) return;
    decay = exp(-s->omega * tau);
    x = s->omega * tau;
    if (s->degree) found[k++] = s->scale * (tau - s->lag + decay * horner(s->ramp_series, n, x) / s->omega);
    found[k++] = s->scale * (1.0 - decay * horner(s->series, n, x));
    for (j = 0; j < s->count; j++) found[k++] = decay * horner(s->polynomials + j * n, n, tau);
    for (j = 0; j <= derivatives; j++) values[j] += found[j];
}

/* Sine.values, added into values[0 .. derivatives] */
static void add_sine(const signals_term *s, double t, int derivatives, double *values) {
    double u, sin_cos[2];
    int k;
    if (t < s->time) return;
    u = s->omega * (t - s->time) + s->phase;
    sin_cos[0] = sin(u);
    sin_cos[1] = cos(u);
    for (k = 0; k <= derivatives; k++) values[k] += s->sine_terms[k] * sin_cos[k % 2];
}

/* Channel.values */
void signals_values(const signals_channel *channel, double t, double values[SIGNALS_MAX_DERIVATIVES + 1]) {
    int k;
    values[0] = channel->offset;
    for (k = 1; k <= channel->derivatives; k++) values[k] = 0.0;
    for (k = 0; k < channel->term_count; k++) {
        const signals_term *term = &channel->terms[k];
        if (term->kind == SIGNALS_SINE) {
            add_sine(term, t, channel->derivatives, values);
        } else {
            add_filtered(term, t, channel->derivatives, values);
        }
    }
}
