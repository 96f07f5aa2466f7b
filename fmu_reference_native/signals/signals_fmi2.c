/* A reference of a description on the FMI 2.0 layer (fmu_native/fmi2_functions.c, interface fmi2_model.h), as the
 * pythonfmu export (fmu_reference/adapter.py, DescribedReference) behaves.
 *
 * Here only what is the reference's: the channels and their terms are constants of the generated
 * signals_description.h (hypersonic_cosim.builder.reference_export: no parameters, every number fixed at export),
 * the values those of signals_core.c at the time the layer's model_clock.h keeps (the Python adapter's time
 * keeping). Every output is a function of time alone, computed when read. Co-Simulation only: no continuous state. */
#include <stdio.h>
#define MODEL_TIMED
#define MODEL_CO_SIMULATION_ONLY  /* the layer supplies the Model Exchange functions it never calls */
#include "fmi2_model.h"
#include "model_clock.h"
#include "signals_core.h"
#include "signals_description.h"

/* plain data (no pointers): an FMU state is a copy of it */
struct model_data {
    model_interface interface;
    model_clock clock;
};

/* no continuous states: the nominals are never read (a C array cannot be empty; the layer copies from it) */
static const double NO_NOMINALS[1] = {1.0};

const model_description MODEL = {SIGNALS_MODEL_IDENTIFIER, SIGNALS_GUID, SIGNALS_VARIABLES, SIGNALS_NAMES,
                                 SIGNALS_CAUSALITY, SIGNALS_TYPES, 0, NO_NOMINALS, sizeof(model_data)};

void model_instantiate(model_data *m, model_interface interface) { m->interface = interface; }

/* the layer sets nothing: every variable is an output */
void model_set_real(model_data *m, unsigned vr, double value) { (void)m; (void)vr; (void)value; }

void model_set_time(model_data *m, double time) { clock_set_time(&m->clock, time); }

int model_enter_initialization(model_data *m, char reason[MODEL_REASON]) {
    (void)reason;
    clock_start(&m->clock);
    return 0;
}

int model_exit_initialization(model_data *m, char reason[MODEL_REASON]) {
    (void)reason;
    clock_start(&m->clock);
    m->clock.initialized = 1;
    return 0;
}

/* output vr: derivative SIGNALS_DERIVATIVE_OF[vr] of channel SIGNALS_CHANNEL_OF[vr], at the clock's time */
int model_get_real(model_data *m, unsigned vr, double *value, char reason[MODEL_REASON]) {
    double values[SIGNALS_MAX_DERIVATIVES + 1];
    (void)reason;
    signals_values(&SIGNALS_CHANNELS[SIGNALS_CHANNEL_OF[vr]], m->clock.time, values);
    *value = values[SIGNALS_DERIVATIVE_OF[vr]];
    return 0;
}

/* DescribedReference.step (ReferenceGenerator's), at the communication point model_set_time gave */
int model_do_step(model_data *m, double dt, char reason[MODEL_REASON]) { return clock_step(&m->clock, dt, reason); }

/* a restored state must be one this reference could have reached: Co-Simulation, a clock a run could reach */
int model_state_restore_check(const model_data *candidate, char reason[MODEL_REASON]) {
    if (candidate->interface != MODEL_CO_SIMULATION) {
        snprintf(reason, MODEL_REASON, "interface %d is not Co-Simulation", (int)candidate->interface);
        return -1;
    }
    return clock_restore_check(&candidate->clock, reason);
}

/* the FMI 2.0 functions: the layer, compiled with this model */
#include "fmi2_functions.c"
