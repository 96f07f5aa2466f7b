/* The reference commands in C: fmu_reference/commands.py (a velocity step through the prefilter
 * w^n / (s + w)^n, an altitude sinusoid plus an altitude step through a prefilter of its own), each with its exact
 * derivatives in closed form, no state.
 * Plain data, no allocation: the commands are fixed-size records (an FMU state copies them). */
#ifndef REFERENCE_CORE_H
#define REFERENCE_CORE_H

/* the prefilter orders n for which the coefficients are those of the Python core to the bit: n! and the series'
 * 1/k! are exact doubles up to 22!, and the C core computes them as products (Python as integers) */
#define REFERENCE_MAX_FILTER_ORDER 23
/* the velocity command's derivatives (V_d''') and the altitude command's (h_d''''): VELOCITY_ORDER, ALTITUDE_ORDER */
#define REFERENCE_VELOCITY_ORDER 3
#define REFERENCE_ALTITUDE_ORDER 4
#define REFERENCE_REASON 256

typedef struct {
    double offset, amplitude, frequency;                  /* [unit of y], [unit of y], [rad/s] */
    int order;
    double terms[REFERENCE_ALTITUDE_ORDER + 1];           /* A w^k (+1, +1, -1, -1)[k mod 4] */
} reference_sinusoid;

typedef struct {
    double offset, amplitude, step_time, bandwidth;       /* [unit of y], [unit of y], [s], [rad/s] */
    int filter_order, order;
    /* the j-th derivative's polynomial in tau, coefficients of tau^p ... tau^0 (p = n - 1), j up to either
     * command's order (the altitude's is the higher) */
    double polynomials[REFERENCE_ALTITUDE_ORDER][REFERENCE_MAX_FILTER_ORDER];
    double series[REFERENCE_MAX_FILTER_ORDER];            /* 1/k!, k = n - 1 ... 0 */
} reference_step;

/* CommandSum((SinusoidCommand, PrefilteredStep)): the altitude command, the sinusoid plus the step */
typedef struct {
    reference_sinusoid sinusoid;
    reference_step step;
} reference_altitude;

/* ReferenceParameters: the FMU's parameters */
typedef struct {
    double V_0, velocity_step, velocity_step_time, prefilter_bandwidth;
    double prefilter_order;                               /* an Integer, as the FMI layer passes it */
    double h_0, altitude_amplitude, altitude_frequency;
    double altitude_step, altitude_step_time, altitude_prefilter_bandwidth;
    double altitude_prefilter_order;                      /* an Integer */
} reference_parameters;

/* ReferenceParameters.commands(): 0, or -1 with the Python core's reason (the parameters are invalid) */
int reference_commands(const reference_parameters *p, reference_step *velocity, reference_altitude *altitude,
                       char reason[REFERENCE_REASON]);

/* derivatives(t): y_d, y_d', ..., y_d^(order) into values[0 .. order] */
void reference_step_derivatives(const reference_step *s, double t, double *values);
void reference_altitude_derivatives(const reference_altitude *a, double t, double *values);

#endif
