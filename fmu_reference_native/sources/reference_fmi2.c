/* The native reference generator on the FMI 2.0 layer (fmu_native/fmi2_functions.c, interface fmi2_model.h).
 *
 * Here only what is the generator's: its instance data and the commands of the parameters (reference_core.c); the
 * time keeping is the Python adapter's (fmu_reference/adapter.py), in the layer's model_clock.h. The outputs are the
 * commands and their derivatives at that time, computed when read. Co-Simulation only: no continuous state. */
#include <stdio.h>
#include <string.h>
#define MODEL_TIMED
#define MODEL_CO_SIMULATION_ONLY  /* the layer supplies the Model Exchange functions it never calls */
#include "fmi2_model.h"
#include "model_clock.h"
#include "reference_core.h"
#include "reference_interface_generated.h"

/* plain data (no pointers): an FMU state is a copy of it */
struct model_data {
    model_interface interface;
    double values[REFERENCE_VARIABLES];  /* parameters, by value reference */
    int built;                           /* the commands are those of the present parameters */
    reference_step velocity;
    reference_altitude altitude;          /* the sinusoid plus the altitude step */
    model_clock clock;
};

/* no continuous states: the nominals are never read (a C array cannot be empty; the layer copies from it) */
static const double NO_NOMINALS[1] = {1.0};

const model_description MODEL = {REFERENCE_MODEL_IDENTIFIER, REFERENCE_GUID, REFERENCE_VARIABLES, REFERENCE_NAMES,
                                 REFERENCE_CAUSALITY, REFERENCE_TYPES, 0, NO_NOMINALS, sizeof(model_data)};

void model_instantiate(model_data *m, model_interface interface) {
    int k;
    m->interface = interface;
    for (k = 0; k < REFERENCE_VARIABLES; k++) m->values[k] = REFERENCE_START[k];
}

void model_set_real(model_data *m, unsigned vr, double value) {
    if (m->values[vr] != value) m->built = 0;
    m->values[vr] = value;
}

void model_set_time(model_data *m, double time) { clock_set_time(&m->clock, time); }

/* ReferenceGenerator._build: the commands of the present parameters */
static int build(model_data *m, char reason[MODEL_REASON]) {
    reference_parameters parameters;
    char why[REFERENCE_REASON];
    if (m->built) return 0;
    reference_parameters_from(m->values, &parameters);
    if (reference_commands(&parameters, &m->velocity, &m->altitude, why) != 0) {
        snprintf(reason, MODEL_REASON, "invalid parameters: %s", why);
        return -1;
    }
    m->built = 1;
    return 0;
}

/* ReferenceGenerator.initialize: the commands, the time at the start, off any grid */
static int initialize(model_data *m, char reason[MODEL_REASON]) {
    if (build(m, reason) != 0) return -1;
    clock_start(&m->clock);
    return 0;
}

int model_enter_initialization(model_data *m, char reason[MODEL_REASON]) { return initialize(m, reason); }

int model_exit_initialization(model_data *m, char reason[MODEL_REASON]) {
    if (initialize(m, reason) != 0) return -1;  /* parameters may have changed in initialization mode */
    m->clock.initialized = 1;
    return 0;
}

int model_get_real(model_data *m, unsigned vr, double *value, char reason[MODEL_REASON]) {
    double velocity[REFERENCE_VELOCITY_ORDER + 1], altitude[REFERENCE_ALTITUDE_ORDER + 1];
    int k = (int)vr - REFERENCE_FIRST_OUTPUT;
    if (REFERENCE_CAUSALITY[vr] == MODEL_PARAMETER) {
        *value = m->values[vr];
        return 0;
    }
    if (build(m, reason) != 0) return -1;
    /* V_d ... V_d''', then h_d ... h_d'''' (the table's order) */
    if (k <= REFERENCE_VELOCITY_ORDER) {
        reference_step_derivatives(&m->velocity, m->clock.time, velocity);
        *value = velocity[k];
    } else {
        reference_altitude_derivatives(&m->altitude, m->clock.time, altitude);
        *value = altitude[k - REFERENCE_VELOCITY_ORDER - 1];
    }
    return 0;
}

/* ReferenceGenerator.step, at the communication point model_set_time gave */
int model_do_step(model_data *m, double dt, char reason[MODEL_REASON]) { return clock_step(&m->clock, dt, reason); }

/* A restored state must be one this generator could have reached: a known interface, a clock a run could reach,
 * and commands that are those of its parameters (bit for bit: the same computation), as the Python adapter
 * rebuilds them from the parameters when it restores a state. */
int model_state_restore_check(const model_data *candidate, char reason[MODEL_REASON]) {
    model_data fresh;
    if (candidate->interface != MODEL_CO_SIMULATION) {
        snprintf(reason, MODEL_REASON, "interface %d is not Co-Simulation", (int)candidate->interface);
        return -1;
    }
    if (clock_restore_check(&candidate->clock, reason) != 0) return -1;
    if (!candidate->built) return 0;  /* nothing computed yet: initialization checks the parameters */
    fresh = *candidate;
    fresh.built = 0;
    if (build(&fresh, reason) != 0) return -1;
    if (memcmp(&fresh.velocity, &candidate->velocity, sizeof fresh.velocity) != 0 ||
        memcmp(&fresh.altitude, &candidate->altitude, sizeof fresh.altitude) != 0) {
        snprintf(reason, MODEL_REASON, "the commands it holds are not those of its parameters");
        return -1;
    }
    return 0;
}

/* the FMI 2.0 functions: the layer, compiled with this model */
#include "fmi2_functions.c"
