/* The adaptive sliding controller's computational core (Xu & Mirmirani, AIAA 2001-4168) in C99, libm only.
 *
 * The same algorithm, in the same operation order, as the Python core (fmu_controller/controller.py and the
 * modules it uses), so that every output equals the Python's to rounding (tests/test_controller_native_core.py
 * measures it): general in m outputs of relative degrees r_i, Gaussian networks over a tensor grid, the
 * adaptation's RK4 step over a communication step with the inputs held, hysteresis sign, dead zone,
 * sigma-modification, the optional command transform u = T w, actuator limits with the freeze, the integral
 * option and the measurement mode with Levant differentiators. Every sum the Python takes with math.fsum is
 * correctly rounded here too (ctrl_fsum, Shewchuk's algorithm as CPython implements it). No FMI here: an FMI
 * layer calls these functions with the values it holds by value reference (the generated
 * controller_description.h says where they are).
 *
 * Inputs, flat: measured = per output (y_i, ..., y_i^(r_i - 1)) one after the other (sum r_i values),
 * references = per output (y_d,i, ..., y_d,i^(r_i)) (sum (r_i + 1) values), network = the networks' input.
 * Outputs (ctrl_outputs), in the FMU's order: u (m), e (m), S (m), ||S||, v (m), f^a (m), mu^a, mu^c, sgn_h,
 * rho, u_bar, limited: 5 m + 7 values.
 */
#ifndef CONTROLLER_CORE_H
#define CONTROLLER_CORE_H

#include <stddef.h>

/* The design constants (the Python's ControllerParameters, same names). Arrays are read at ctrl_new only
 * (the core copies them); NULL for an optional array: k_I (none: the paper's law), lipschitz (only needed
 * with measurement = 1), output_filter, output_lead and blend_rate (none), centre_at_start and centre_reference (all 0), command_min and command_max (no range), command_rate (no
 * rate limit), command_transform (none: the command is the law's w). */
typedef struct {
    int outputs;                      /* m */
    int dimension;                    /* number of network inputs */
    const int *relative_degrees;      /* m: r_i */
    const double *bandwidths;         /* m: lambda_i [1/s] */
    double k_pd, sigma_v, sigma_f, sigma_mu, delta_mu, Delta, b, eps_mu, Phi;
    const double *k_f;                /* m */
    double k_mu, mu_initial;
    const int *f_nodes;               /* dimension */
    double f_width;
    const int *mu_nodes;              /* dimension */
    double mu_width;
    const double *network_centre;     /* dimension */
    const double *network_scale;      /* dimension */
    int hysteresis_initial;           /* +1 or -1 */
    const int *centre_at_start;       /* dimension, 0 or 1; or NULL */
    const int *centre_reference;      /* dimension, 0 or the output (from 1) whose reference is the centre; or NULL */
    const double *command_min;        /* m, or NULL */
    const double *command_max;        /* m, or NULL */
    const double *command_rate;       /* m, or NULL */
    const double *command_transform;  /* m x m row by row, u_j = sum_i T[j m + i] w_i; or NULL */
    double first_step, max_step;      /* [s] */
    const double *k_I;                /* m, or NULL */
    const double *k_lin;              /* m, or NULL: the linear feedback u_i - k_lin,i S_i / b [1/s] */
    const double *k_layer;            /* m, or NULL: the in-layer feedback's gains, multiples of k_pd [1] */
    double layer_filter;              /* the in-layer feedback's low-pass time constant [s]; 0: unfiltered */
    int measurement;                  /* 0: derivatives supplied; 1: estimated; 2: the highest estimated */
    const double *lipschitz;          /* m, or NULL */
    int differentiator_extra_order;   /* 0 or 1 */
    double layer_gain;                /* measurement >= 1: Phi >= G / omega_i, the differentiators' bandwidths at
                                       * their mean innovations [units of Phi per s]; 0: Phi as designed */
    const double *output_filter;      /* m, or NULL: the complementary filters' crossovers kappa_i [1/s] */
    const double *output_lead;        /* m, or NULL: the leads tau_i of the measured orders [s], 0: none */
    const double *blend_rate;         /* m, or NULL: the blends' rates a_i [1/s], 0: none */
    int protected_input;              /* the protected network input, from 1; 0: none */
    int protected_output;             /* the output whose surface carries the protection, from 1 */
    double protection_limit;          /* where the protection's dead zone starts [units of the input] */
    double protection_gain;           /* [units of S per unit of the input]; 0: no protection */
    double protection_lead;           /* [s]: dz(x + lead x'), x' the backward difference; 0: dz(x) */
} ctrl_parameters;

typedef struct ctrl_core ctrl_core;

#define CTRL_MESSAGE_SIZE 512

/* 0 when admissible; else 1 and the Python check()'s message in message (the first inadmissible constant). */
int ctrl_check(const ctrl_parameters *p, char *message, size_t size);

/* A new core at the design's start (weights 0, hysteresis at hysteresis_initial); NULL with the reason in
 * message for invalid parameters or when memory runs out. */
ctrl_core *ctrl_new(const ctrl_parameters *p, char *message, size_t size);
void ctrl_free(ctrl_core *core);

/* The reason the last call that returned non-zero refused (a non-finite input, a state it cannot take). */
const char *ctrl_message(const ctrl_core *core);

/* Sizes: m, network inputs, Gaussians of the f networks and of the mu network, outputs, state values. */
int ctrl_outputs_count(const ctrl_core *core);
int ctrl_network_inputs(const ctrl_core *core);
int ctrl_f_size(const ctrl_core *core);
int ctrl_mu_size(const ctrl_core *core);
int ctrl_output_count(const ctrl_core *core);
size_t ctrl_state_size(const ctrl_core *core);

/* start_at: centre the normalisation of the inputs marked centre_at_start on network now and, when
 * positions is not NULL, take them as the previous command (known[j] = 0: unknown, NULL: all known). */
int ctrl_start_at(ctrl_core *core, const double *network, const double *positions, const int *known);

/* input_terms: what the inputs alone determine (errors, surfaces, known terms, Gaussians); 0 or 1 (refused:
 * a non-finite input, the message says which; the previous terms stay). */
int ctrl_input_terms(ctrl_core *core, const double *measured, const double *references, const double *network);
/* law: the command and diagnostics of the current terms with the current weights (the state is not changed);
 * 1 without terms (none yet, or a state was set since). */
int ctrl_law(ctrl_core *core);
/* evaluate = input_terms then law. */
int ctrl_evaluate(ctrl_core *core, const double *measured, const double *references, const double *network);
/* The outputs of the last law, in the FMU's order (5 m + 7 values). */
void ctrl_outputs(const ctrl_core *core, double *out);
/* advance: integrate the weights over dt [s] with the inputs of the last law held; commit sgn_h, the command,
 * the integral and the differentiators' samples. adapt = 0: the weights stay. Needs a law since the last
 * advance or state change (1 otherwise, nothing changed). */
int ctrl_advance(ctrl_core *core, double dt, int adapt);

/* The whole state (weights, hysteresis memory, centre, previous command, last step, integral,
 * differentiators) as ctrl_state_size doubles, and back, bit for bit; set refuses (1) a malformed state. */
void ctrl_get_state(const ctrl_core *core, double *state);
int ctrl_set_state(ctrl_core *core, const double *state);

/* The correctly rounded sum of x[0..n-1] (Python's math.fsum); a non-finite term or an overflow gives the
 * IEEE sum of the non-finite terms (NaN for inf - inf), or the overflowed infinity. */
double ctrl_fsum(const double *x, size_t n);

#endif
