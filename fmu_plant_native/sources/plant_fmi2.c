/* FMI 2.0 wrapper of the native plant: Model Exchange and Co-Simulation in one library.
 *
 * Everything FMI lives here, the plant in plant_model.c. The variables are the generated table
 * (plant_interface_generated.h, from fmu_plant.variables): parameters and inputs are kept by value
 * reference in one array, outputs are computed from the core's state when read. Each function checks
 * the FMI 2.0 calling sequence and its arguments and refuses with fmi2Error and a logged reason; a step
 * or derivative the plant's validity refuses is fmi2Discard with the core's reason, as in the Python
 * plant. Messages above fmi2OK are always passed to the logger (they say why a call failed); debug
 * messages only with logging on. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "plant_model.h"
#include "plant_interface_generated.h"

/* the FMI 2.0 states an instance can be in (bit flags, so that a call names the states it is allowed in) */
typedef enum {
    INSTANTIATED = 1, INITIALIZATION = 2, EVENT = 4, CONTINUOUS = 8, STEP_COMPLETE = 16, STEP_FAILED = 32,
    TERMINATED = 64, ERROR = 128
} model_state;
#define ANY_STATE 255
#define INITIALIZED (EVENT | CONTINUOUS | STEP_COMPLETE | STEP_FAILED | TERMINATED)

/* what an FMU state holds: everything but the instance's identity (plain data, no pointers) */
typedef struct {
    model_state state;
    double time;
    double values[PLANT_VARIABLES];   /* parameters and inputs, by value reference */
    int started;                       /* trim and simulation are those of the present parameters */
    plant_trim_point trim;
    plant_simulation sim;
} plant_data;

typedef struct {
    plant_data data;
    fmi2Type type;
    char *name;
    fmi2CallbackFunctions callbacks;
    int logging_on;
} instance;

/* a serialized FMU state: this tag and size, then the plant_data */
static const char SERIAL_TAG[16] = "HypersonicNat01";

static void logf_(instance *c, fmi2Status status, const char *category, const char *format, ...) {
    char message[1024];
    va_list args;
    if (c->callbacks.logger == NULL || (status == fmi2OK && !c->logging_on)) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, category, "%s", message);
}

/* log "<function>: <reason>" at error level; returns fmi2Error */
static fmi2Status refuse(instance *c, const char *function, const char *format, ...) {
    char reason[768];
    va_list args;
    va_start(args, format);
    vsnprintf(reason, sizeof reason, format, args);
    va_end(args);
    logf_(c, fmi2Error, "logStatusError", "%s: %s", function, reason);
    return fmi2Error;
}

static const char *state_name(model_state s) {
    switch (s) {
    case INSTANTIATED: return "instantiated";
    case INITIALIZATION: return "initialization mode";
    case EVENT: return "event mode";
    case CONTINUOUS: return "continuous-time mode";
    case STEP_COMPLETE: return "step complete";
    case STEP_FAILED: return "step failed";
    case TERMINATED: return "terminated";
    default: return "error";
    }
}

/* 0 where the call is allowed in the instance's state (and interface), else the refusal is logged */
static int out_of_sequence(instance *c, const char *function, int allowed) {
    if (c->data.state & allowed) return 0;
    logf_(c, fmi2Error, "logStatusError", "%s: call out of sequence: not allowed in %s", function,
          state_name(c->data.state));
    return 1;
}

static int wrong_interface(instance *c, const char *function, fmi2Type needed) {
    if (c->type == needed) return 0;
    logf_(c, fmi2Error, "logStatusError", "%s: only for a %s instance", function,
          needed == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return 1;
}

static void restart(instance *c) {
    int k;
    memset(&c->data, 0, sizeof c->data);
    c->data.state = INSTANTIATED;
    for (k = 0; k < PLANT_VARIABLES; k++) c->data.values[k] = PLANT_START[k];
}

/* the trim and simulation of the present parameters (computed once per change of a parameter) */
static fmi2Status start(instance *c, const char *function) {
    plant_configuration config;
    char reason[PLANT_REASON];
    if (c->data.started) return fmi2OK;
    plant_configuration_from(c->data.values, &config);
    if (plant_start(&config, &c->data.trim, &c->data.sim, reason) != 0) {
        logf_(c, fmi2Error, "logStatusError", "%s: invalid parameters: %s", function, reason);
        return fmi2Error;
    }
    c->data.started = 1;
    return fmi2OK;
}

/* the applied inputs: Co-Simulation has them from its steps (the elevator's rate limit acts per substep);
 * Model Exchange applies the deflection limit and the throttle range to the input as it is (no rate limit:
 * it would need a state of its own) */
static void applied(const instance *c, double *throttle, double *elevator) {
    const plant_actuators *a = &c->data.sim.config.actuators;
    if (c->type == fmi2CoSimulation) {
        *throttle = c->data.sim.throttle;
        *elevator = c->data.sim.elevator;
    } else {
        *throttle = plant_applied_throttle(a, c->data.values[VR_beta_c]);
        *elevator = plant_clipped_elevator(a, c->data.values[VR_delta_e]);
    }
}

/* the value of a variable the core computes: calculated parameter, output, derivative */
static double computed(instance *c, fmi2ValueReference vr) {
    const plant_simulation *sim = &c->data.sim;
    double out[10], rates[7], throttle, elevator;
    int k = (int)vr - PLANT_FIRST_OUTPUT;
    switch (vr) {
    case VR_V_trim: return c->data.trim.state[0];
    case VR_alpha_trim: return c->data.trim.state[3];
    case VR_beta_trim: return c->data.trim.inputs[0];
    case VR_delta_e_trim: return c->data.trim.inputs[1];
    default: break;
    }
    applied(c, &throttle, &elevator);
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
    case VR_V_measured: return sim->state[0];  /* noise-free: a nonzero noise is refused at initialization */
    default: return sim->state[2];             /* h_measured */
    }
}

static fmi2Status get_values(instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                             double value[], int integer) {
    size_t i;
    if (out_of_sequence(c, function, ANY_STATE & ~ERROR)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= PLANT_VARIABLES || PLANT_INTEGER[vr[i]] != integer)
            return refuse(c, function, "value reference %u is not a%s variable of " PLANT_MODEL_IDENTIFIER,
                          vr[i], integer ? "n Integer" : " Real");
        if (PLANT_CAUSALITY[vr[i]] == PLANT_PARAMETER || PLANT_CAUSALITY[vr[i]] == PLANT_INPUT) {
            value[i] = c->data.values[vr[i]];
        } else {
            if (start(c, function) != fmi2OK) return fmi2Error;
            value[i] = computed(c, vr[i]);
        }
    }
    return fmi2OK;
}

static fmi2Status set_values(instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                             const double value[], int integer) {
    size_t i;
    char text[32];
    if (out_of_sequence(c, function, ANY_STATE & ~(ERROR | TERMINATED))) return fmi2Error;
    for (i = 0; i < nvr; i++) {  /* all checked before any is set: a refused call changes nothing */
        fmi2ValueReference r = vr[i];
        if (r >= PLANT_VARIABLES || PLANT_INTEGER[r] != integer)
            return refuse(c, function, "value reference %u is not a%s variable of " PLANT_MODEL_IDENTIFIER,
                          r, integer ? "n Integer" : " Real");
        if (PLANT_CAUSALITY[r] != PLANT_PARAMETER && PLANT_CAUSALITY[r] != PLANT_INPUT)
            return refuse(c, function, "%s is not a parameter or an input: it cannot be set", PLANT_NAMES[r]);
        if (PLANT_CAUSALITY[r] == PLANT_PARAMETER && !(c->data.state & (INSTANTIATED | INITIALIZATION)))
            return refuse(c, function, "parameter %s is fixed: it can be set only before the end of initialization",
                          PLANT_NAMES[r]);
        if (PLANT_CAUSALITY[r] == PLANT_INPUT && !isfinite(value[i])) {
            plant_repr(value[i], text);
            return refuse(c, function, "input %s = %s refused: it is not finite (the input keeps its value)",
                          PLANT_NAMES[r], text);
        }
    }
    for (i = 0; i < nvr; i++) {
        if (PLANT_CAUSALITY[vr[i]] == PLANT_PARAMETER && c->data.values[vr[i]] != value[i]) c->data.started = 0;
        c->data.values[vr[i]] = value[i];
    }
    return fmi2OK;
}

/* ---- common functions ------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    instance *c;
    (void)fmuResourceLocation;  /* the plant needs no resources */
    (void)visible;
    if (functions == NULL || functions->logger == NULL) return NULL;  /* nowhere to say why anything fails */
    c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->callbacks = *functions;
    c->type = fmuType;
    c->logging_on = loggingOn;
    c->name = malloc(strlen(instanceName ? instanceName : "") + 1);
    if (c->name == NULL) { free(c); return NULL; }
    strcpy(c->name, instanceName ? instanceName : "");
    if (instanceName == NULL || instanceName[0] == '\0' || fmuGUID == NULL || strcmp(fmuGUID, PLANT_GUID) != 0 ||
        (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation)) {
        logf_(c, fmi2Error, "logStatusError", "fmi2Instantiate: %s", instanceName == NULL || !instanceName[0]
              ? "the instance name is empty" : (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation)
              ? "unknown FMU type" : "the GUID is not this FMU's (" PLANT_GUID "): the model description and the "
              "binary do not belong together");
        free(c->name);
        free(c);
        return NULL;
    }
    restart(c);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    instance *c = component;
    if (c == NULL) return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    instance *c = component;
    (void)nCategories;  /* every category follows loggingOn */
    (void)categories;
    c->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    instance *c = component;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (out_of_sequence(c, "fmi2SetupExperiment", INSTANTIATED)) return fmi2Error;
    c->data.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2EnterInitializationMode", INSTANTIATED)) return fmi2Error;
    if (start(c, "fmi2EnterInitializationMode") != fmi2OK) {
        c->data.state = ERROR;
        return fmi2Error;
    }
    c->data.state = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2ExitInitializationMode", INITIALIZATION)) return fmi2Error;
    if (start(c, "fmi2ExitInitializationMode") != fmi2OK) {  /* parameters set in initialization mode */
        c->data.state = ERROR;
        return fmi2Error;
    }
    c->data.state = c->type == fmi2ModelExchange ? EVENT : STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2Terminate", EVENT | CONTINUOUS | STEP_COMPLETE | STEP_FAILED)) return fmi2Error;
    c->data.state = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component) {
    restart(component);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", vr, nvr, value, 0);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", vr, nvr, value, 0);
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    double values[PLANT_VARIABLES];
    size_t i;
    if (nvr > PLANT_VARIABLES) return refuse((instance *)component, "fmi2GetInteger", "too many value references");
    if (get_values(component, "fmi2GetInteger", vr, nvr, values, 1) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = (fmi2Integer)values[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    double values[PLANT_VARIABLES];
    size_t i;
    if (nvr > PLANT_VARIABLES) return refuse((instance *)component, "fmi2SetInteger", "too many value references");
    for (i = 0; i < nvr; i++) values[i] = value[i];
    return set_values(component, "fmi2SetInteger", vr, nvr, values, 1);
}

/* the plant has no Boolean and no String variables: only an empty request is valid */
static fmi2Status none_of_type(instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr) {
    if (nvr == 0) return fmi2OK;
    logf_(c, fmi2Error, "logStatusError", "%s: value reference %u is not a variable of this type (the plant has "
          "Real and Integer variables only)", function, vr[0]);
    return fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)value;
    return none_of_type(c, "fmi2GetBoolean", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)value;
    return none_of_type(c, "fmi2SetBoolean", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)value;
    return none_of_type(c, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)value;
    return none_of_type(c, "fmi2SetString", vr, nvr);
}

/* ---- FMU state --------------------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2GetFMUstate", ANY_STATE & ~ERROR)) return fmi2Error;
    if (*FMUstate == NULL) *FMUstate = malloc(sizeof(plant_data));
    if (*FMUstate == NULL) return refuse(c, "fmi2GetFMUstate", "out of memory");
    memcpy(*FMUstate, &c->data, sizeof(plant_data));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate) {
    instance *c = component;
    if (FMUstate == NULL) return refuse(c, "fmi2SetFMUstate", "the FMU state is NULL");
    memcpy(&c->data, FMUstate, sizeof(plant_data));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *FMUstate) {
    (void)component;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate FMUstate, size_t *size) {
    (void)component;
    (void)FMUstate;
    *size = sizeof SERIAL_TAG + sizeof(size_t) + sizeof(plant_data);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    instance *c = component;
    size_t length = sizeof(plant_data);
    if (size != sizeof SERIAL_TAG + sizeof length + length)
        return refuse(c, "fmi2SerializeFMUstate", "the buffer has %zu bytes, fmi2SerializedFMUstateSize said %zu",
                      size, sizeof SERIAL_TAG + sizeof length + length);
    memcpy(serializedState, SERIAL_TAG, sizeof SERIAL_TAG);
    memcpy(serializedState + sizeof SERIAL_TAG, &length, sizeof length);
    memcpy(serializedState + sizeof SERIAL_TAG + sizeof length, FMUstate, length);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    instance *c = component;
    size_t length = 0;
    if (size >= sizeof SERIAL_TAG + sizeof length)
        memcpy(&length, serializedState + sizeof SERIAL_TAG, sizeof length);
    if (size != sizeof SERIAL_TAG + sizeof length + sizeof(plant_data) || length != sizeof(plant_data) ||
        memcmp(serializedState, SERIAL_TAG, sizeof SERIAL_TAG) != 0)
        return refuse(c, "fmi2DeSerializeFMUstate", "these %zu bytes are not a serialized state of this FMU", size);
    if (*FMUstate == NULL) *FMUstate = malloc(sizeof(plant_data));
    if (*FMUstate == NULL) return refuse(c, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(*FMUstate, serializedState + sizeof SERIAL_TAG + sizeof length, sizeof(plant_data));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return refuse((instance *)c, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative "
                  "is false)");
}

/* ---- Model Exchange ---------------------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component component) {
    instance *c = component;
    if (wrong_interface(c, "fmi2EnterEventMode", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2EnterEventMode", EVENT | CONTINUOUS)) return fmi2Error;
    c->data.state = EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component component, fmi2EventInfo *info) {
    instance *c = component;
    if (wrong_interface(c, "fmi2NewDiscreteStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2NewDiscreteStates", EVENT)) return fmi2Error;
    /* no discrete states, no time events: the plant is continuous */
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component component) {
    instance *c = component;
    if (wrong_interface(c, "fmi2EnterContinuousTimeMode", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2EnterContinuousTimeMode", EVENT)) return fmi2Error;
    c->data.state = CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component component, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    instance *c = component;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (wrong_interface(c, "fmi2CompletedIntegratorStep", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2CompletedIntegratorStep", CONTINUOUS)) return fmi2Error;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component component, fmi2Real time) {
    instance *c = component;
    if (wrong_interface(c, "fmi2SetTime", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2SetTime", EVENT | CONTINUOUS)) return fmi2Error;
    if (!isfinite(time)) return refuse(c, "fmi2SetTime", "the time is not finite");
    c->data.time = time;
    return fmi2OK;
}

static int wrong_size(instance *c, const char *function, size_t n, size_t expected, const char *what) {
    if (n == expected) return 0;
    logf_(c, fmi2Error, "logStatusError", "%s: %zu %s given, the plant has %zu", function, n, what, expected);
    return 1;
}

fmi2Status fmi2SetContinuousStates(fmi2Component component, const fmi2Real x[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2SetContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2SetContinuousStates", EVENT | CONTINUOUS) ||
        wrong_size(c, "fmi2SetContinuousStates", nx, 7, "states")) return fmi2Error;
    memcpy(c->data.sim.state, x, 7 * sizeof x[0]);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component component, fmi2Real x[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2GetContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetContinuousStates", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetContinuousStates", nx, 7, "states")) return fmi2Error;
    memcpy(x, c->data.sim.state, 7 * sizeof x[0]);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component component, fmi2Real x_nominal[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2GetNominalsOfContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetNominalsOfContinuousStates", ANY_STATE & ~ERROR) ||
        wrong_size(c, "fmi2GetNominalsOfContinuousStates", nx, 7, "states")) return fmi2Error;
    memcpy(x_nominal, PLANT_NOMINALS, sizeof PLANT_NOMINALS);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component component, fmi2Real derivatives[], size_t nx) {
    instance *c = component;
    double throttle, elevator;
    char reason[PLANT_REASON], time[32];
    if (wrong_interface(c, "fmi2GetDerivatives", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetDerivatives", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetDerivatives", nx, 7, "derivatives")) return fmi2Error;
    if (plant_check_envelope(&c->data.sim, c->data.sim.state, reason) != 0) {
        plant_repr(c->data.time, time);
        logf_(c, fmi2Discard, "logStatusDiscard", "fmi2GetDerivatives at t = %s s refused: %s", time, reason);
        return fmi2Discard;
    }
    applied(c, &throttle, &elevator);
    plant_rates(&c->data.sim, c->data.sim.state, throttle, elevator, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component component, fmi2Real eventIndicators[], size_t ni) {
    instance *c = component;
    (void)eventIndicators;
    /* none: the right-hand side is continuous (the clipped inputs and the thrust law's kink at beta = 1 change
     * its slope, not its value), so an integrator needs no event to step across them */
    if (wrong_interface(c, "fmi2GetEventIndicators", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetEventIndicators", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetEventIndicators", ni, 0, "event indicators")) return fmi2Error;
    return fmi2OK;
}

/* ---- Co-Simulation ----------------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    instance *c = component;
    char reason[PLANT_REASON], time[32];
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (wrong_interface(c, "fmi2DoStep", fmi2CoSimulation) || out_of_sequence(c, "fmi2DoStep", STEP_COMPLETE))
        return fmi2Error;
    if (plant_step(&c->data.sim, c->data.values[VR_beta_c], c->data.values[VR_delta_e], communicationStepSize,
                   reason) != 0) {
        plant_repr(currentCommunicationPoint, time);
        logf_(c, fmi2Discard, "logStatusDiscard", "step at t = %s s refused: %s", time, reason);
        c->data.state = STEP_FAILED;
        return fmi2Discard;
    }
    c->data.time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return refuse((instance *)c, "fmi2CancelStep", "the plant steps synchronously: there is no step to cancel");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse((instance *)c, "fmi2SetRealInputDerivatives", "not provided (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse((instance *)c, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder is 0)");
}

static fmi2Status no_status(instance *c, const char *function) {
    logf_(c, fmi2Discard, "logStatusDiscard", "%s: the plant steps synchronously: no asynchronous status",
          function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetStringStatus");
}
