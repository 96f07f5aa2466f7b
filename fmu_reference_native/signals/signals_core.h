/* The reference signals of a description in C: fmu_reference/signals.py's evaluation, per channel an offset plus a
 * sum of terms (prefiltered steps and ramps, sines) with their exact derivatives, no state. The terms' coefficients
 * are the Python core's, written into the generated signals_description.h (hypersonic_cosim.builder.reference_export):
 * the C core computes none, it evaluates them in the Python core's operations and order. */
#ifndef SIGNALS_CORE_H
#define SIGNALS_CORE_H

/* the highest derivative of a channel (hypersonic_cosim.builder.reference_description.MAX_DERIVATIVES) */
#define SIGNALS_MAX_DERIVATIVES 8

typedef enum { SIGNALS_FILTERED, SIGNALS_SINE } signals_kind;

/* FilteredInput (a step or a ramp through omega^n / (s + omega)^n) or Sine */
typedef struct {
    signals_kind kind;
    double time;                /* [s] where it starts */
    double omega;               /* [rad/s]: the prefilter's bandwidth, or the sine's angular frequency */
    double scale;               /* a filtered step's amplitude [unit of y] or ramp's slope [unit of y / s] */
    double lag;                 /* a ramp's n / omega [s] */
    double phase;               /* a sine's [rad] */
    int degree;                 /* a filtered input's: 0 a step, 1 a ramp */
    int order;                  /* a filtered input's prefilter order n: each polynomial's number of coefficients */
    int count;                  /* how many polynomials */
    const double *series;       /* n coefficients of the step response's sum_{k<n} x^k / k!, highest power first */
    const double *ramp_series;  /* n coefficients of the ramp response's sum_{k<n} (n - k) x^k / k! (a ramp) */
    const double *polynomials;  /* count polynomials in tau of n coefficients, one after the other: g, g', ... */
    const double *sine_terms;   /* a sine's A omega^k (+1, +1, -1, -1)[k mod 4], k = 0 .. the channel's derivatives */
} signals_term;

typedef struct {
    double offset;              /* [unit of y] */
    int derivatives;            /* the highest derivative it gives */
    int term_count;
    const signals_term *terms;
} signals_channel;

/* Channel.values: y, y', ..., y^(derivatives) at time t [s] into values[0 .. derivatives] */
void signals_values(const signals_channel *channel, double t, double values[SIGNALS_MAX_DERIVATIVES + 1]);

#endif
