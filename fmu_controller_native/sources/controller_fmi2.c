/* The native adaptive sliding controller on the FMI 2.0 layer (fmu_native/fmi2_functions.c, interface
 * fmi2_model.h), behaving as the pythonfmu controller FMU (fmu_controller/adapter.py) does.
 *
 * Here only what is the controller's: its instance data and the core's calls (controller_core.c); the
 * variables, their value references and the core's parameters come from the header generated from the
 * controller description (controller_description.h, hypersonic_cosim.builder.controller_c), the layer's
 * tables of causalities and types from controller_fmi2_tables.h (hypersonic_cosim.builder.native_controller).
 *
 * The layer copies the instance data into FMU states, so it is plain data: the core's state as the flat array
 * of doubles ctrl_get_state gives (arrays sized for the grids the FMU was exported with, see CTRL_F_CAPACITY),
 * and the outputs of the present inputs. The core itself (ctrl_new: its arrays and grids, some 3 us to make)
 * lives in the layer's cache slot (MODEL_CACHED, fmi2_model.h) from one call to the next: made from the
 * parameters and given the instance's state where the slot is empty (the layer empties it whenever a parameter
 * is set, at fmi2Reset and fmi2SetFMUstate), its state copied back into the instance data after every call that
 * changes it, and dropped by any call that fails half way, so that the instance data alone always say what the
 * core holds (an FMU state is a copy of them) and a core remade from them is the same. As in the pythonfmu FMU:
 * the outputs are those of the present inputs whenever read (computed once per set of inputs); a step commits
 * the command of its inputs and integrates the weights with them held, and the outputs after it hold that
 * command until an input is set; until the first step the networks' operating point follows the inputs (the
 * first step fixes it). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#define MODEL_CACHED  /* the core, kept between calls (see above) */
#define MODEL_CO_SIMULATION_ONLY  /* the layer supplies the Model Exchange functions it never calls */
#include "fmi2_model.h"
#include "model_repr.h"
#include "controller_core.h"
#include "controller_description.h"
#include "controller_fmi2_tables.h"

/* The largest networks the instance data holds: the exported grids by default (a source FMU can be compiled
 * for finer ones with -DCTRL_F_CAPACITY=N -DCTRL_MU_CAPACITY=N); a finer grid set as parameters is refused at
 * initialization with that reason. */
#ifndef CTRL_F_CAPACITY
#define CTRL_F_CAPACITY CTRL_F_SIZE
#endif
#ifndef CTRL_MU_CAPACITY
#define CTRL_MU_CAPACITY CTRL_MU_SIZE
#endif
/* ctrl_get_state's layout (controller_core.c): weights, sgn_h, centre, previous command (set flag, then per
 * command known and value), last step, integral, per output with a differentiator its flag, z_0..z_n,
 * n <= r_i - 1 + extra order <= r_i, and its mean innovation, with the complementary filters their flag and y^ (sum r_i; measurement 2
 * has both), with the blends the clock, a flag and the coefficients (sum r_i), with the protection a flag, the
 * last excess and the last protected input */
#define CTRL_STATE_CAPACITY (CTRL_OUTPUTS * CTRL_F_CAPACITY + CTRL_MU_CAPACITY + 1 + CTRL_NETWORK_INPUTS + 1 \
                             + 2 * CTRL_OUTPUTS + 1 + CTRL_OUTPUTS + CTRL_MEASURED_SIZE + 3 * CTRL_OUTPUTS \
                             + 1 + CTRL_MEASURED_SIZE + 2 + CTRL_MEASURED_SIZE + 3)

/* plain data (no pointers): an FMU state is a copy of it */
struct model_data {
    double values[CTRL_VARIABLES];     /* parameters and inputs, by value reference */
    int initialized;                    /* state holds the core of the present parameters */
    int started;                        /* the first step is taken: the networks' operating point is fixed */
    int current;                        /* outputs are those of the present inputs and state */
    int state_size;                     /* ctrl_state_size of that core (four ints: no padding in the record) */
    double state[CTRL_STATE_CAPACITY];
    double outputs[CTRL_OUTPUT_COUNT];
};

/* no continuous states: the nominals are never read (a C array cannot be empty; the layer copies from it) */
static const double NO_NOMINALS[1] = {1.0};

const model_description MODEL = {CTRL_MODEL_IDENTIFIER, CTRL_GUID, CTRL_VARIABLES, CTRL_NAMES, CTRL_FMI_CAUSALITY,
                                 CTRL_FMI_TYPES, 0, NO_NOMINALS, sizeof(model_data)};

void model_instantiate(model_data *m, model_interface interface) {
    int k;
    (void)interface;  /* Co-Simulation only (no continuous states) */
    for (k = 0; k < CTRL_VARIABLES; k++) m->values[k] = CTRL_START[k];
}

void model_set_real(model_data *m, unsigned vr, double value) {
    if (CTRL_CAUSALITY[vr] == CTRL_PARAMETER) m->initialized = 0;  /* the core is remade from the parameters */
    m->values[vr] = value;
    m->current = 0;  /* as the Python FMU's inputs_changed: any set of an input recomputes the outputs */
}

/* The pythonfmu FMU's checks at initialization: every parameter finite (fmu_runtime.slave), then the core's
 * (ctrl_check, the Python check()'s messages), then what the instance data holds. 0, or -1 with the reason. */
static int check_parameters(const double *values, char reason[MODEL_REASON]) {
    ctrl_parameter_storage storage;
    ctrl_parameters p;
    char message[CTRL_MESSAGE_SIZE], text[32];
    long f_size = 1, mu_size = 1;
    int k;
    for (k = 0; k < CTRL_VARIABLES; k++)
        if (CTRL_CAUSALITY[k] == CTRL_PARAMETER && !isfinite(values[k])) {
            model_repr(values[k], text);
            snprintf(reason, MODEL_REASON, "invalid parameters: %s = %s is not finite", CTRL_NAMES[k], text);
            return -1;
        }
    ctrl_parameters_from(values, &storage, &p);
    if (ctrl_check(&p, message, sizeof message)) {
        snprintf(reason, MODEL_REASON, "invalid parameters: %.480s", message);
        return -1;
    }
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) {
        f_size *= p.f_nodes[k];
        mu_size *= p.mu_nodes[k];
        if (f_size > CTRL_F_CAPACITY || mu_size > CTRL_MU_CAPACITY) {
            snprintf(reason, MODEL_REASON, "invalid parameters: the grids f_nodes and mu_nodes give more Gaussians "
                     "than this native FMU holds (%d per f network, %d in the mu network: the grids it was "
                     "exported with; compile its sources with -DCTRL_F_CAPACITY=N -DCTRL_MU_CAPACITY=N for finer "
                     "ones)", CTRL_F_CAPACITY, CTRL_MU_CAPACITY);
            return -1;
        }
    }
    return 0;
}

/* A core of the parameters `values` at its start, checked as at initialization unless `checked` (ctrl_new
 * checks them again); NULL with the reason. */
static ctrl_core *new_core(const double *values, int checked, char reason[MODEL_REASON]) {
    ctrl_parameter_storage storage;
    ctrl_parameters p;
    ctrl_core *core;
    char message[CTRL_MESSAGE_SIZE];
    if (!checked && check_parameters(values, reason) != 0) return NULL;
    ctrl_parameters_from(values, &storage, &p);
    core = ctrl_new(&p, message, sizeof message);
    if (core == NULL) snprintf(reason, MODEL_REASON, "invalid parameters: %.480s", message);
    return core;
}

void model_cache_free(void *cache) { ctrl_free(cache); }

/* a call failed half way: the cached core may hold what the instance data do not, it is remade from them */
static void forget(void **cache) {
    ctrl_free(*cache);
    *cache = NULL;
}

/* The core of the present parameters holding the instance's state: the cached one, else one made (its start
 * state if not initialized yet, which the instance then takes) and cached; NULL with the reason. */
static ctrl_core *core_of(model_data *m, void **cache, char reason[MODEL_REASON]) {
    ctrl_core *core;
    if (*cache != NULL) return *cache;  /* it holds m->state: each call that changes one copies it to the other */
    core = new_core(m->values, m->initialized, reason);
    if (core == NULL) return NULL;
    if (ctrl_state_size(core) > CTRL_STATE_CAPACITY) {  /* the layout above outgrown: refuse, never overrun */
        snprintf(reason, MODEL_REASON, "the core's state (%d values) exceeds the %d this FMU holds",
                 (int)ctrl_state_size(core), CTRL_STATE_CAPACITY);
        ctrl_free(core);
        return NULL;
    }
    if (!m->initialized) {
        m->state_size = (int)ctrl_state_size(core);
        ctrl_get_state(core, m->state);
        m->initialized = 1;
        m->started = 0;
    } else if (ctrl_set_state(core, m->state) != 0) {
        snprintf(reason, MODEL_REASON, "%.500s", ctrl_message(core));
        ctrl_free(core);
        return NULL;
    }
    *cache = core;
    return core;
}

/* The input terms of the present inputs (after centring the networks on them before the first step, as the
 * Python FMU's refresh does), then the law: 0, or -1 with the core's reason. */
static int evaluate(model_data *m, ctrl_core *core, char reason[MODEL_REASON]) {
    double measured[CTRL_MEASURED_SIZE], references[CTRL_REFERENCE_SIZE], network[CTRL_NETWORK_INPUTS];
    double positions[CTRL_OUTPUTS];
    int known[CTRL_OUTPUTS], k, any = 0;
    for (k = 0; k < CTRL_MEASURED_SIZE; k++) measured[k] = m->values[CTRL_MEASURED_VR[k]];
    for (k = 0; k < CTRL_REFERENCE_SIZE; k++) references[k] = m->values[CTRL_REFERENCE_VR[k]];
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) network[k] = m->values[CTRL_NETWORK_VR[k]];
    if (!m->started) {
        for (k = 0; k < CTRL_OUTPUTS; k++) {
            known[k] = CTRL_POSITION_VR[k] >= 0;
            positions[k] = known[k] ? m->values[CTRL_POSITION_VR[k]] : 0.0;
            any |= known[k];
        }
        /* the Python FMU passes a position per command, None where it has no input for it */
        if (ctrl_start_at(core, network, any ? positions : NULL, known) != 0) {
            snprintf(reason, MODEL_REASON, "%.500s", ctrl_message(core));
            return -1;
        }
    }
    if (ctrl_input_terms(core, measured, references, network) != 0 || ctrl_law(core) != 0) {
        snprintf(reason, MODEL_REASON, "%.500s", ctrl_message(core));
        return -1;
    }
    return 0;
}

/* the outputs of the present inputs, computed once per set of inputs */
static int refresh(model_data *m, void **cache, char reason[MODEL_REASON]) {
    ctrl_core *core;
    if (m->initialized && m->current) return 0;
    core = core_of(m, cache, reason);
    if (core == NULL) return -1;
    if (evaluate(m, core, reason) != 0) {
        forget(cache);
        return -1;
    }
    ctrl_outputs(core, m->outputs);
    ctrl_get_state(core, m->state);  /* the centre start_at took, as the Python core holds it */
    m->current = 1;
    return 0;
}

int model_enter_initialization(model_data *m, char reason[MODEL_REASON], void **cache) {
    m->initialized = 0;  /* the Python FMU's initialize: the core of the parameters, checked */
    m->current = 0;
    forget(cache);
    return refresh(m, cache, reason);
}

/* parameters may have changed in initialization mode: the core is remade then (model_set_real, and the layer
 * empties the cache) */
int model_exit_initialization(model_data *m, char reason[MODEL_REASON], void **cache) {
    return refresh(m, cache, reason);
}

int model_get_real(model_data *m, unsigned vr, double *value, char reason[MODEL_REASON], void **cache) {
    if (CTRL_CAUSALITY[vr] != CTRL_OUTPUT) {
        *value = m->values[vr];
        return 0;
    }
    if (refresh(m, cache, reason) != 0) return -1;
    *value = m->outputs[vr - CTRL_FIRST_OUTPUT];
    return 0;
}

/* The pythonfmu FMU's warning at its first step when the host's step exceeds max_step (adapter._beyond_max_step,
 * in its words): 1 with the warning in `reason`, else 0. */
static int beyond_max_step(const double *values, double dt, char reason[MODEL_REASON]) {
    ctrl_parameter_storage storage;
    ctrl_parameters p;
    char step[32], largest[32], layer[32], widened[32];
    ctrl_parameters_from(values, &storage, &p);
    if (!(dt > p.max_step * (1 + 1e-9))) return 0;
    model_repr(dt, step);
    model_repr(p.max_step, largest);
    model_repr(p.Phi, layer);
    model_repr(p.Phi * (dt / p.max_step), widened);  /* as the core's fit_boundary_layer widens it */
    snprintf(reason, MODEL_REASON, "the host's communication step = %s s exceeds max_step = %s s, the largest step "
             "the design's Phi = %s holds for: the boundary layer is widened to Phi = %s (Phi times the step over "
             "max_step, which keeps it stable), the steady tracking errors with it; for the design's accuracy at "
             "this step set Phi and max_step (docs: the controller, 'The controller where it is dropped')", step,
             largest, layer, widened);
    return 1;
}

/* The command of the present inputs committed and the weights integrated over dt with the inputs held; the
 * outputs then hold that command until an input is set (model_set_real clears `current`), as the Python FMU's
 * do: whatever the host's order the plant receives the one sequence of commands the rate limit counts from. */
int model_do_step(model_data *m, double dt, char reason[MODEL_REASON], void **cache) {
    ctrl_core *core;
    char text[32];
    if (!(dt > 0.0 && isfinite(dt))) {  /* the Python FMU's refusal, in its words */
        model_repr(dt, text);
        snprintf(reason, MODEL_REASON, "the communication step %s s must be finite and > 0", text);
        return -1;
    }
    core = core_of(m, cache, reason);
    if (core == NULL) return -1;
    if (evaluate(m, core, reason) != 0) {
        forget(cache);
        return -1;
    }
    ctrl_outputs(core, m->outputs);
    if (ctrl_advance(core, dt, 1) != 0) {
        snprintf(reason, MODEL_REASON, "%.500s", ctrl_message(core));
        forget(cache);
        return -1;
    }
    ctrl_get_state(core, m->state);
    m->current = 1;
    if (m->started) return 0;
    m->started = 1;  /* the operating point of the first step stays */
    return beyond_max_step(m->values, dt, reason);
}

/* A restored state must be one this controller could have reached: its inputs finite, its flags 0 or 1, and,
 * once initialized, its parameters passing initialization's checks and its core state one a core of those
 * parameters takes (ctrl_set_state's checks), of that core's size. */
int model_state_restore_check(const model_data *candidate, char reason[MODEL_REASON]) {
    ctrl_core *core;
    int k;
    for (k = 0; k < CTRL_VARIABLES; k++)
        if (CTRL_CAUSALITY[k] == CTRL_INPUT && !isfinite(candidate->values[k])) {
            snprintf(reason, MODEL_REASON, "input %s is not finite", CTRL_NAMES[k]);
            return -1;
        }
    if ((candidate->initialized != 0 && candidate->initialized != 1) || (candidate->started != 0 &&
        candidate->started != 1) || (candidate->current != 0 && candidate->current != 1)) {
        snprintf(reason, MODEL_REASON, "its flags are not 0 or 1");
        return -1;
    }
    if (!candidate->initialized) return 0;  /* nothing computed yet: initialization checks the parameters */
    core = new_core(candidate->values, 0, reason);  /* the parameters' checks, as at initialization */
    if (core == NULL) return -1;
    if ((size_t)candidate->state_size != ctrl_state_size(core)) {
        snprintf(reason, MODEL_REASON, "its core state has %d values, the core of its parameters %d",
                 candidate->state_size, (int)ctrl_state_size(core));
    } else if (ctrl_set_state(core, candidate->state) != 0) {
        snprintf(reason, MODEL_REASON, "%.500s", ctrl_message(core));
    } else {
        ctrl_free(core);
        return 0;
    }
    ctrl_free(core);
    return -1;
}

/* the FMI 2.0 functions: the layer, compiled with this model */
#include "fmi2_functions.c"
