/* The native plant on the FMI 2.0 layer (fmu_native/fmi2_functions.c, interface fmi2_model.h).
 *
 * Here only what is the plant's: its instance data, the variables the core computes, and the core's calls
 * (plant_model.c); the variables are the generated table (plant_interface_generated.h, from
 * fmu_plant.variables). Parameters and inputs are kept by value reference in one array; outputs are computed
 * from the core's state when read; the trim is computed once per change of a parameter. A step or derivative
 * the plant's validity refuses is a discard with the core's reason, as in the Python plant. The plant's time
 * (its elevator fault acts from a time on) is the core's own, from fmi2SetupExperiment's start time on. */
#define MODEL_TIMED
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "fmi2_model.h"
#include "model_repr.h"
#include "plant_model.h"
#include "plant_interface_generated.h"

/* plain data (no pointers): an FMU state is a copy of it */
struct model_data {
    model_interface interface;
    double values[PLANT_VARIABLES];   /* parameters and inputs, by value reference */
    int started;                       /* trim and simulation are those of the present parameters */
    int initialized;                   /* past fmi2ExitInitializationMode: the core keeps its time */
    double start_time;                 /* [s] fmi2SetupExperiment's */
    plant_trim_point trim;
    plant_simulation sim;
};

const model_description MODEL = {PLANT_MODEL_IDENTIFIER, PLANT_GUID, PLANT_VARIABLES, PLANT_NAMES, PLANT_CAUSALITY,
                                 PLANT_TYPES, PLANT_STATES, PLANT_NOMINALS, sizeof(model_data)};

void model_instantiate(model_data *m, model_interface interface) {
    int k;
    m->interface = interface;
    for (k = 0; k < PLANT_VARIABLES; k++) m->values[k] = PLANT_START[k];
}

void model_set_real(model_data *m, unsigned vr, double value) {
    if (PLANT_CAUSALITY[vr] == MODEL_PARAMETER && m->values[vr] != value) m->started = 0;
    m->values[vr] = value;
}

/* fmi2SetupExperiment's start time, then each step's communication point: the core counts its own time from
 * the start (as HypersonicPlant does), so only the start time is kept */
void model_set_time(model_data *m, double time) {
    if (m->initialized || m->start_time == time) return;
    m->start_time = time;
    m->started = 0;  /* started again, from the new start time */
}

/* the trim and simulation of the present parameters */
static int start(model_data *m, char reason[MODEL_REASON]) {
    plant_configuration config;
    char why[PLANT_REASON];
    if (m->started) return 0;
    plant_configuration_from(m->values, &config);
    if (plant_start(&config, m->start_time, &m->trim, &m->sim, why) != 0) {
        snprintf(reason, MODEL_REASON, "invalid parameters: %.490s", why);
        return -1;
    }
    /* Model Exchange has no time event here (the layer announces none) to put the fault's jump of der(q) at:
       refused rather than integrated across by a solver that does not know of it */
    if (m->interface == MODEL_MODEL_EXCHANGE && config.fault.factor != 1.0) {
        char text[32];
        model_repr(config.fault.factor, text);
        snprintf(reason, MODEL_REASON, "invalid parameters: elevator_fault_factor = %s: the native plant's Model "
                 "Exchange has no elevator fault (no time event at elevator_fault_time); set "
                 "elevator_fault_factor = 1 or use Co-Simulation", text);
        return -1;
    }
    /* the sensors sample, lag and draw at communication points, which Model Exchange has none of */
    if (m->interface == MODEL_MODEL_EXCHANGE && m->sim.sensing) {
        snprintf(reason, MODEL_REASON, "invalid parameters: the native plant's Model Exchange has no sensor suite "
                 "(its channels sample, lag and draw noise at communication points): set every sensor "
                 "parameter (noise, bias, lag, sample period) to 0 or use Co-Simulation");
        return -1;
    }
    m->started = 1;
    return 0;
}

int model_enter_initialization(model_data *m, char reason[MODEL_REASON]) { return start(m, reason); }
int model_exit_initialization(model_data *m, char reason[MODEL_REASON]) {
    if (start(m, reason) != 0) return -1;
    m->initialized = 1;
    return 0;
}

/* the applied inputs: Co-Simulation has them from its steps (the elevator's rate limit acts per substep);
 * Model Exchange applies the deflection limit and the throttle range to the input as it is (no rate limit:
 * it would need a state of its own) */
static void applied(const model_data *m, double *throttle, double *elevator) {
    const plant_actuators *a = &m->sim.config.actuators;
    if (m->interface == MODEL_CO_SIMULATION) {
        *throttle = m->sim.throttle;
        *elevator = m->sim.elevator;
    } else {
        *throttle = plant_applied_throttle(a, m->values[VR_beta_c]);
        *elevator = plant_clipped_elevator(a, m->values[VR_delta_e]);
    }
}

/* the value of a variable the core computes: calculated parameter, output, derivative */
static double computed(const model_data *m, unsigned vr) {
    const plant_simulation *sim = &m->sim;
    double out[10], rates[7], throttle, elevator;
    int k = (int)vr - PLANT_FIRST_OUTPUT;
    switch (vr) {
    case VR_V_trim: return m->trim.state[0];
    case VR_alpha_trim: return m->trim.state[3];
    case VR_beta_trim: return m->trim.inputs[0];
    case VR_delta_e_trim: return m->trim.inputs[1];
    default: break;
    }
    applied(m, &throttle, &elevator);
    if (vr >= PLANT_FIRST_DERIVATIVE) {
        plant_rates(sim, sim->state, throttle, elevator, rates);
        return rates[vr - PLANT_FIRST_DERIVATIVE];
    }
    if (k < 7) return sim->state[k];
    if (k < 17) {
        plant_outputs(sim, sim->state, out);
        return out[k - 7];
    }
    switch (vr) {
    case VR_delta_e_actual: return elevator;
    case VR_beta_c_actual: return throttle;
    default: return plant_measured(sim, (int)vr - VR_V_measured);  /* V_measured ... h_ddot_measured */
    }
}

int model_get_real(model_data *m, unsigned vr, double *value, char reason[MODEL_REASON]) {
    if (PLANT_CAUSALITY[vr] == MODEL_PARAMETER || PLANT_CAUSALITY[vr] == MODEL_INPUT) {
        *value = m->values[vr];
        return 0;
    }
    if (start(m, reason) != 0) return -1;
    *value = computed(m, vr);
    return 0;
}

int model_do_step(model_data *m, double dt, char reason[MODEL_REASON]) {
    return plant_step(&m->sim, m->values[VR_beta_c], m->values[VR_delta_e], dt, reason);
}

void model_get_states(const model_data *m, double x[]) { memcpy(x, m->sim.state, sizeof m->sim.state); }
void model_set_states(model_data *m, const double x[]) { memcpy(m->sim.state, x, sizeof m->sim.state); }

int model_derivatives(model_data *m, double dx[], char reason[MODEL_REASON]) {
    double throttle, elevator;
    if (plant_check_envelope(&m->sim, m->sim.state, reason) != 0) return -1;
    applied(m, &throttle, &elevator);
    plant_rates(&m->sim, m->sim.state, throttle, elevator, dx);
    return 0;
}

/* A restored state must be one this plant could have reached: its parameters pass initialization's checks
 * and give the trim and configuration it holds (bit for bit: the same computation), its inputs are finite, and
 * a Co-Simulation state (only ever an accepted step's) is inside the model's validity. */
int model_state_restore_check(const model_data *candidate, char reason[MODEL_REASON]) {
    model_data fresh;
    char name[64];
    int k;
    if (candidate->interface != MODEL_CO_SIMULATION && candidate->interface != MODEL_MODEL_EXCHANGE) {
        snprintf(reason, MODEL_REASON, "unknown interface %d", (int)candidate->interface);
        return -1;
    }
    for (k = 0; k < PLANT_VARIABLES; k++) {
        if (PLANT_CAUSALITY[k] == MODEL_INPUT && !isfinite(candidate->values[k])) {
            snprintf(reason, MODEL_REASON, "input %s is not finite", PLANT_NAMES[k]);
            return -1;
        }
    }
    if (!candidate->started) return 0;  /* nothing computed yet: initialization checks the parameters */
    fresh = *candidate;
    fresh.started = 0;
    if (start(&fresh, reason) != 0) return -1;
    if (memcmp(&fresh.trim, &candidate->trim, sizeof fresh.trim) != 0 ||
        memcmp(&fresh.sim.config, &candidate->sim.config, sizeof fresh.sim.config) != 0) {
        snprintf(reason, MODEL_REASON, "the trim or the configuration it holds is not that of its parameters");
        return -1;
    }
    if (candidate->interface == MODEL_CO_SIMULATION) {
        if (!isfinite(candidate->sim.time)) {
            snprintf(reason, MODEL_REASON, "its time is not finite");
            return -1;
        }
        if (plant_check_envelope(&candidate->sim, candidate->sim.state, reason) != 0) return -1;
        if (!(fabs(candidate->sim.elevator) <= candidate->sim.config.actuators.elevator_limit) ||
            !(candidate->sim.throttle >= candidate->sim.config.actuators.throttle_min &&
              candidate->sim.throttle <= candidate->sim.config.actuators.throttle_max)) {
            strcpy(name, fabs(candidate->sim.elevator) <= candidate->sim.config.actuators.elevator_limit
                   ? "throttle" : "elevator deflection");
            snprintf(reason, MODEL_REASON, "the applied %s is beyond its limits", name);
            return -1;
        }
    }
    return 0;
}

/* the FMI 2.0 functions: the layer, compiled with this model */
#include "fmi2_functions.c"
