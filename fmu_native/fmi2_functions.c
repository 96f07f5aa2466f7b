/* The generic FMI 2.0 layer of the native FMUs: Model Exchange and Co-Simulation in one library, below the model
 * interface of fmi2_model.h (in the manner of the Modelica Reference-FMUs' fmi2Functions.c).
 *
 * A model file includes this file at its end, so that each FMU compiles the layer with its model and no FMU
 * carries a copy of it. What is here: the FMI 2.0 calling sequence (every function names the states it is
 * allowed in and refuses others with fmi2Error and a logged reason); logging through the host's callback, by
 * category; get and set by value reference, checked against the model's generated tables; FMU states as one
 * checked record (header: magic, version, the model's GUID, the interface, the payload's size; the payload;
 * a checksum over the payload), then the model's own checks of the restored values; Co-Simulation steps;
 * Model Exchange where the model has continuous states. Messages above fmi2OK always reach the logger (they
 * say why a call failed); debug messages only for the categories switched on. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "fmi2_model.h"
#include "model_repr.h"

/* the FMI 2.0 states an instance can be in (bit flags, so that a call names the states it is allowed in) */
typedef enum {
    INSTANTIATED = 1, INITIALIZATION = 2, EVENT = 4, CONTINUOUS = 8, STEP_COMPLETE = 16, STEP_FAILED = 32,
    TERMINATED = 64, ERROR = 128
} fmi_state;
#define ANY_STATE 255
#define INITIALIZED (EVENT | CONTINUOUS | STEP_COMPLETE | STEP_FAILED | TERMINATED)

/* the log categories of the model description (hypersonic_cosim.builder.native_fmu writes the same list) */
static const char *const CATEGORIES[] = {"logStatusDiscard", "logStatusError", "logAll"};
#define N_CATEGORIES (sizeof CATEGORIES / sizeof CATEGORIES[0])
#define LOG_ALL 2

typedef struct {
    fmi_state state;
    double time;
    fmi2Type type;
    char *name;
    fmi2CallbackFunctions callbacks;
    int debug[N_CATEGORIES];   /* debug messages of each category on */
    model_data *data;          /* MODEL.data_size bytes */
#ifdef MODEL_CACHED
    void *cache;               /* the model's cache slot (fmi2_model.h): NULL until the model fills it */
#endif
} instance;

/* The cache slot passed to a cached model's computing calls, and its emptying where the model data changes
 * under it (fmi2_model.h says where); nothing for a model without MODEL_CACHED. */
#ifdef MODEL_CACHED
#define CACHE(c) , &(c)->cache
static void drop_cache(instance *c) {
    model_cache_free(c->cache);
    c->cache = NULL;
}
/* after a set of values (checked, so every reference is a variable's): a parameter changed, the cache is stale */
static void values_set(instance *c, const fmi2ValueReference vr[], size_t nvr) {
    size_t i;
    for (i = 0; i < nvr; i++)
        if (MODEL.causality[vr[i]] == MODEL_PARAMETER) {
            drop_cache(c);
            return;
        }
}
#else
#define CACHE(c)
#define drop_cache(c) ((void)(c))
#define values_set(c, vr, nvr) ((void)0)
#endif

/* ---- logging --------------------------------------------------------------------------------------------- */

/* a message of category `category` (an index of CATEGORIES): above fmi2OK always, fmi2OK when switched on */
static void log_message(instance *c, fmi2Status status, int category, const char *format, ...) {
    char message[1024];
    va_list args;
    if (c->callbacks.logger == NULL || (status == fmi2OK && !c->debug[category])) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, CATEGORIES[category], "%s", message);
}

/* log "<function>: <reason>" at error level; returns fmi2Error */
static fmi2Status refuse(instance *c, const char *function, const char *format, ...) {
    char reason[MODEL_REASON + 256];
    va_list args;
    va_start(args, format);
    vsnprintf(reason, sizeof reason, format, args);
    va_end(args);
    log_message(c, fmi2Error, 1, "%s: %s", function, reason);
    return fmi2Error;
}

/* ---- the calling sequence -------------------------------------------------------------------------------- */

static const char *state_name(fmi_state s) {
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

/* 0 where the call is allowed in the instance's state, else the refusal is logged */
static int out_of_sequence(instance *c, const char *function, int allowed) {
    if (c->state & allowed) return 0;
    refuse(c, function, "call out of sequence: not allowed in %s", state_name(c->state));
    return 1;
}

static int wrong_interface(instance *c, const char *function, fmi2Type needed) {
    if (c->type == needed) return 0;
    refuse(c, function, "only for a %s instance", needed == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return 1;
}

static int wrong_size(instance *c, const char *function, size_t n, size_t expected, const char *what) {
    if (n == expected) return 0;
    refuse(c, function, "%zu %s given, %s has %zu", n, what, MODEL.identifier, expected);
    return 1;
}

static void restart(instance *c) {
    drop_cache(c);
    memset(c->data, 0, MODEL.data_size);
    c->state = INSTANTIATED;
    c->time = 0.0;
    model_instantiate(c->data, c->type == fmi2ModelExchange ? MODEL_MODEL_EXCHANGE : MODEL_CO_SIMULATION);
}

/* ---- values by value reference --------------------------------------------------------------------------- */

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean"};

static int not_of_type(instance *c, const char *function, fmi2ValueReference vr, model_type type) {
    if (vr < MODEL.variables && MODEL.type[vr] == type) return 0;
    refuse(c, function, "value reference %u is not a%s %s variable of %s", vr, type == MODEL_INTEGER ? "n" : "",
           TYPE_NAMES[type], MODEL.identifier);
    return 1;
}

static fmi2Status get_value(instance *c, const char *function, fmi2ValueReference vr, model_type type,
                            double *value) {
    char reason[MODEL_REASON];
    if (not_of_type(c, function, vr, type)) return fmi2Error;
    if (model_get_real(c->data, vr, value, reason CACHE(c)) != 0) return refuse(c, function, "%s", reason);
    return fmi2OK;
}

/* every element checked before any is set: a refused call changes nothing */
static fmi2Status check_values(instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                               model_type type, const double *real) {
    size_t i;
    if (out_of_sequence(c, function, ANY_STATE & ~(ERROR | TERMINATED))) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (not_of_type(c, function, r, type)) return fmi2Error;
        if (MODEL.causality[r] != MODEL_PARAMETER && MODEL.causality[r] != MODEL_INPUT)
            return refuse(c, function, "%s is not a parameter or an input: it cannot be set", MODEL.names[r]);
        if (MODEL.causality[r] == MODEL_PARAMETER && !(c->state & (INSTANTIATED | INITIALIZATION)))
            return refuse(c, function, "parameter %s is fixed: it can be set only before the end of initialization",
                          MODEL.names[r]);
        if (real != NULL && MODEL.causality[r] == MODEL_INPUT && !isfinite(real[i])) {
            char text[32];
            model_repr(real[i], text);
            return refuse(c, function, "input %s = %s refused: it is not finite (the input keeps its value)",
                          MODEL.names[r], text);
        }
    }
    return fmi2OK;
}

/* ---- common functions ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    instance *c;
    const char *problem = NULL;
    size_t k;
    (void)fmuResourceLocation;  /* the models need no resources */
    (void)visible;
    if (functions == NULL || functions->logger == NULL) return NULL;  /* nowhere to say why anything fails */
    c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->callbacks = *functions;
    c->type = fmuType;
    for (k = 0; k < N_CATEGORIES; k++) c->debug[k] = loggingOn;
    c->name = malloc(strlen(instanceName ? instanceName : "") + 1);
    c->data = calloc(1, MODEL.data_size);
    if (c->name == NULL || c->data == NULL) {
        free(c->name);
        free(c->data);
        free(c);
        return NULL;
    }
    strcpy(c->name, instanceName ? instanceName : "");
    if (instanceName == NULL || instanceName[0] == '\0') problem = "the instance name is empty";
    else if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) problem = "unknown FMU type";
    else if (fmuType == fmi2ModelExchange && MODEL.continuous_states == 0)
        problem = "this FMU has no Model Exchange interface";
    else if (fmuGUID == NULL || strcmp(fmuGUID, MODEL.guid) != 0)
        problem = "the GUID is not this FMU's: the model description and the binary do not belong together";
    if (problem != NULL) {
        refuse(c, "fmi2Instantiate", "%s (this FMU: %s, GUID %s)", problem, MODEL.identifier, MODEL.guid);
        free(c->name);
        free(c->data);
        free(c);
        return NULL;
    }
    restart(c);
    log_message(c, fmi2OK, LOG_ALL, "fmi2Instantiate: %s instance of %s", fmuType == fmi2ModelExchange
                ? "a Model Exchange" : "a Co-Simulation", MODEL.identifier);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    instance *c = component;
    if (c == NULL) return;
    drop_cache(c);
    free(c->data);
    free(c->name);
    free(c);
}

/* no categories: all of them follow loggingOn; else those named (an unknown name is refused, nothing changed) */
fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    instance *c = component;
    size_t i, k;
    for (i = 0; i < nCategories; i++) {
        for (k = 0; k < N_CATEGORIES && (categories[i] == NULL || strcmp(categories[i], CATEGORIES[k])); k++) {}
        if (k == N_CATEGORIES)
            return refuse(c, "fmi2SetDebugLogging", "unknown log category %s (the categories: logStatusDiscard, "
                          "logStatusError, logAll)", categories[i] ? categories[i] : "NULL");
    }
    for (k = 0; k < N_CATEGORIES; k++) {
        int named = nCategories == 0;
        for (i = 0; i < nCategories; i++) named |= strcmp(categories[i], CATEGORIES[k]) == 0;
        if (named) c->debug[k] = loggingOn;
    }
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    instance *c = component;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (out_of_sequence(c, "fmi2SetupExperiment", INSTANTIATED)) return fmi2Error;
    c->time = startTime;
#ifdef MODEL_TIMED
    model_set_time(c->data, startTime);
#endif
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    instance *c = component;
    char reason[MODEL_REASON];
    if (out_of_sequence(c, "fmi2EnterInitializationMode", INSTANTIATED)) return fmi2Error;
    if (model_enter_initialization(c->data, reason CACHE(c)) != 0) {
        c->state = ERROR;
        return refuse(c, "fmi2EnterInitializationMode", "%s", reason);
    }
    c->state = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    instance *c = component;
    char reason[MODEL_REASON];
    if (out_of_sequence(c, "fmi2ExitInitializationMode", INITIALIZATION)) return fmi2Error;
    if (model_exit_initialization(c->data, reason CACHE(c)) != 0) {  /* parameters set in initialization mode */
        c->state = ERROR;
        return refuse(c, "fmi2ExitInitializationMode", "%s", reason);
    }
    c->state = c->type == fmi2ModelExchange ? EVENT : STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2Terminate", EVENT | CONTINUOUS | STEP_COMPLETE | STEP_FAILED)) return fmi2Error;
    c->state = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component) {
    restart(component);
    return fmi2OK;
}

/* get: any state but error; the model computes what it computes */
#define GET_FUNCTION(NAME, FMI_TYPE, TYPE, CONVERT)                                                                \
    fmi2Status NAME(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, FMI_TYPE value[]) {      \
        instance *c = component;                                                                                \
        size_t i;                                                                                               \
        double v;                                                                                               \
        if (out_of_sequence(c, #NAME, ANY_STATE & ~ERROR)) return fmi2Error;                                    \
        for (i = 0; i < nvr; i++) {                                                                             \
            if (get_value(c, #NAME, vr[i], TYPE, &v) != fmi2OK) return fmi2Error;                               \
            value[i] = CONVERT;                                                                                 \
        }                                                                                                       \
        return fmi2OK;                                                                                          \
    }
GET_FUNCTION(fmi2GetReal, fmi2Real, MODEL_REAL, v)
GET_FUNCTION(fmi2GetInteger, fmi2Integer, MODEL_INTEGER, (fmi2Integer)v)
GET_FUNCTION(fmi2GetBoolean, fmi2Boolean, MODEL_BOOLEAN, v != 0.0 ? fmi2True : fmi2False)

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    instance *c = component;
    size_t i;
    if (check_values(c, "fmi2SetReal", vr, nvr, MODEL_REAL, value) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_real(c->data, vr[i], value[i]);
    values_set(c, vr, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    instance *c = component;
    size_t i;
    if (check_values(c, "fmi2SetInteger", vr, nvr, MODEL_INTEGER, NULL) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_real(c->data, vr[i], (double)value[i]);
    values_set(c, vr, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    instance *c = component;
    size_t i;
    if (check_values(c, "fmi2SetBoolean", vr, nvr, MODEL_BOOLEAN, NULL) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_real(c->data, vr[i], value[i] ? 1.0 : 0.0);
    values_set(c, vr, nvr);
    return fmi2OK;
}

/* the layer has no String variables: only an empty request is valid */
static fmi2Status no_strings(instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr) {
    if (nvr == 0) return fmi2OK;
    return refuse(c, function, "value reference %u is not a String variable of %s (it has none)", vr[0],
                  MODEL.identifier);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)value;
    return no_strings(c, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)value;
    return no_strings(c, "fmi2SetString", vr, nvr);
}

/* ---- FMU state ------------------------------------------------------------------------------------------- *
 * An FMU state, in memory as serialized, is one record of bytes (little or big endian as the platform: a state
 * is restored on the platform that made it, the header says which model and layer version):
 *   header   magic "FMI2STAT" (8) | version (uint32) | interface (uint32) | GUID (48, zero padded) |
 *            payload size (uint64)
 *   payload  the instance's FMI state (uint32) | 4 zero bytes | time (double) | the model's data
 *   checksum FNV-1a (64 bits) of the payload */

static const char STATE_MAGIC[8] = {'F', 'M', 'I', '2', 'S', 'T', 'A', 'T'};
#define STATE_VERSION 1u
#define GUID_BYTES 48
#define HEADER_BYTES (8 + 4 + 4 + GUID_BYTES + 8)
#define PAYLOAD_BYTES (4 + 4 + 8 + MODEL.data_size)
#define STATE_BYTES (HEADER_BYTES + PAYLOAD_BYTES + 8)

static uint64_t checksum(const unsigned char *bytes, size_t n) {
    uint64_t hash = 14695981039346656037u;  /* FNV-1a's offset basis and prime */
    size_t i;
    for (i = 0; i < n; i++) hash = (hash ^ bytes[i]) * 1099511628211u;
    return hash;
}

static void write_state(const instance *c, unsigned char *out) {
    uint32_t version = STATE_VERSION, interface = (uint32_t)c->type, state = (uint32_t)c->state, zero = 0;
    uint64_t size = PAYLOAD_BYTES, sum;
    char guid[GUID_BYTES] = {0};
    unsigned char *payload = out + HEADER_BYTES;
    strncpy(guid, MODEL.guid, GUID_BYTES - 1);
    memcpy(out, STATE_MAGIC, 8);
    memcpy(out + 8, &version, 4);
    memcpy(out + 12, &interface, 4);
    memcpy(out + 16, guid, GUID_BYTES);
    memcpy(out + 16 + GUID_BYTES, &size, 8);
    memcpy(payload, &state, 4);
    memcpy(payload + 4, &zero, 4);
    memcpy(payload + 8, &c->time, 8);
    memcpy(payload + 16, c->data, MODEL.data_size);
    sum = checksum(payload, PAYLOAD_BYTES);
    memcpy(payload + PAYLOAD_BYTES, &sum, 8);
}

/* fmi2OK where `bytes` is a state this instance can take: header, checksum, FMI state, the model's checks */
static fmi2Status check_state(instance *c, const char *function, const unsigned char *bytes, size_t n,
                              model_data *scratch) {
    uint32_t version, interface, state;
    uint64_t size, sum;
    char reason[MODEL_REASON];
    const unsigned char *payload = bytes + HEADER_BYTES;
    if (n < HEADER_BYTES || memcmp(bytes, STATE_MAGIC, 8) != 0)
        return refuse(c, function, "these %zu bytes are not a serialized state of this FMU (no FMI2STAT header)", n);
    memcpy(&version, bytes + 8, 4);
    memcpy(&interface, bytes + 12, 4);
    memcpy(&size, bytes + 16 + GUID_BYTES, 8);
    if (version != STATE_VERSION)
        return refuse(c, function, "the state has version %u of the state format, this FMU reads version %u",
                      (unsigned)version, STATE_VERSION);
    if (memchr(bytes + 16, '\0', GUID_BYTES) == NULL || strcmp((const char *)bytes + 16, MODEL.guid) != 0)
        return refuse(c, function, "the state is another FMU's (GUID %.38s, this FMU's is %s)",
                      (const char *)bytes + 16, MODEL.guid);
    if (interface != (uint32_t)c->type)
        return refuse(c, function, "the state is of a %s instance, this one is %s", interface == fmi2ModelExchange
                      ? "Model Exchange" : "Co-Simulation", c->type == fmi2ModelExchange ? "Model Exchange" :
                      "Co-Simulation");
    if (size != PAYLOAD_BYTES || n != STATE_BYTES)
        return refuse(c, function, "these %zu bytes are not a serialized state of this FMU (%zu bytes with a payload "
                      "of %zu, the header says %llu)", n, (size_t)STATE_BYTES, (size_t)PAYLOAD_BYTES,
                      (unsigned long long)size);
    memcpy(&sum, payload + PAYLOAD_BYTES, 8);
    if (sum != checksum(payload, PAYLOAD_BYTES))
        return refuse(c, function, "the state is damaged: its payload's checksum is %016llx, the record says %016llx",
                      (unsigned long long)checksum(payload, PAYLOAD_BYTES), (unsigned long long)sum);
    memcpy(&state, payload, 4);
    if (!(state & INITIALIZED) && state != INSTANTIATED && state != INITIALIZATION)
        return refuse(c, function, "the state's FMI state %u is not one a state can be taken in", (unsigned)state);
    memcpy(scratch, payload + 16, MODEL.data_size);
    if (model_state_restore_check(scratch, reason) != 0)
        return refuse(c, function, "the state's values are not valid: %s", reason);
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate) {
    instance *c = component;
    if (out_of_sequence(c, "fmi2GetFMUstate", ANY_STATE & ~ERROR)) return fmi2Error;
    if (*FMUstate == NULL) *FMUstate = malloc(STATE_BYTES);
    if (*FMUstate == NULL) return refuse(c, "fmi2GetFMUstate", "out of memory");
    write_state(c, *FMUstate);
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate) {
    instance *c = component;
    model_data *scratch;
    const unsigned char *payload = (const unsigned char *)FMUstate + HEADER_BYTES;
    uint32_t state;
    if (FMUstate == NULL) return refuse(c, "fmi2SetFMUstate", "the FMU state is NULL");
    scratch = malloc(MODEL.data_size);
    if (scratch == NULL) return refuse(c, "fmi2SetFMUstate", "out of memory");
    if (check_state(c, "fmi2SetFMUstate", FMUstate, STATE_BYTES, scratch) != fmi2OK) {
        free(scratch);
        return fmi2Error;
    }
    memcpy(&state, payload, 4);
    c->state = (fmi_state)state;
    memcpy(&c->time, payload + 8, 8);
    memcpy(c->data, scratch, MODEL.data_size);
    free(scratch);
    drop_cache(c);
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
    *size = STATE_BYTES;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    instance *c = component;
    if (size != STATE_BYTES)
        return refuse(c, "fmi2SerializeFMUstate", "the buffer has %zu bytes, fmi2SerializedFMUstateSize said %zu",
                      size, (size_t)STATE_BYTES);
    memcpy(serializedState, FMUstate, STATE_BYTES);
    return fmi2OK;
}

/* checked here as at fmi2SetFMUstate, so that a damaged record is refused where it enters */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    instance *c = component;
    model_data *scratch = malloc(MODEL.data_size);
    fmi2Status status;
    if (scratch == NULL) return refuse(c, "fmi2DeSerializeFMUstate", "out of memory");
    status = check_state(c, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, scratch);
    free(scratch);
    if (status != fmi2OK) return status;
    if (*FMUstate == NULL) *FMUstate = malloc(STATE_BYTES);
    if (*FMUstate == NULL) return refuse(c, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(*FMUstate, serializedState, STATE_BYTES);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return refuse(c, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative is false)");
}

/* ---- Model Exchange -------------------------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component component) {
    instance *c = component;
    if (wrong_interface(c, "fmi2EnterEventMode", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2EnterEventMode", EVENT | CONTINUOUS)) return fmi2Error;
    c->state = EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component component, fmi2EventInfo *info) {
    instance *c = component;
    if (wrong_interface(c, "fmi2NewDiscreteStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2NewDiscreteStates", EVENT)) return fmi2Error;
    /* no discrete states, no time events: the models of this layer are continuous */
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
    c->state = CONTINUOUS;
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
    c->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component component, const fmi2Real x[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2SetContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2SetContinuousStates", EVENT | CONTINUOUS) ||
        wrong_size(c, "fmi2SetContinuousStates", nx, MODEL.continuous_states, "states")) return fmi2Error;
    model_set_states(c->data, x);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component component, fmi2Real x[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2GetContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetContinuousStates", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetContinuousStates", nx, MODEL.continuous_states, "states")) return fmi2Error;
    model_get_states(c->data, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component component, fmi2Real x_nominal[], size_t nx) {
    instance *c = component;
    if (wrong_interface(c, "fmi2GetNominalsOfContinuousStates", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetNominalsOfContinuousStates", ANY_STATE & ~ERROR) ||
        wrong_size(c, "fmi2GetNominalsOfContinuousStates", nx, MODEL.continuous_states, "states")) return fmi2Error;
    memcpy(x_nominal, MODEL.nominals, nx * sizeof x_nominal[0]);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component component, fmi2Real derivatives[], size_t nx) {
    instance *c = component;
    char reason[MODEL_REASON], time[32];
    if (wrong_interface(c, "fmi2GetDerivatives", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetDerivatives", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetDerivatives", nx, MODEL.continuous_states, "derivatives")) return fmi2Error;
    if (model_derivatives(c->data, derivatives, reason CACHE(c)) != 0) {
        model_repr(c->time, time);
        log_message(c, fmi2Discard, 0, "fmi2GetDerivatives at t = %s s refused: %s", time, reason);
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component component, fmi2Real eventIndicators[], size_t ni) {
    instance *c = component;
    (void)eventIndicators;
    /* none: the models of this layer have continuous right-hand sides (a kink changes a slope, not a value) */
    if (wrong_interface(c, "fmi2GetEventIndicators", fmi2ModelExchange) ||
        out_of_sequence(c, "fmi2GetEventIndicators", INITIALIZATION | INITIALIZED) ||
        wrong_size(c, "fmi2GetEventIndicators", ni, 0, "event indicators")) return fmi2Error;
    return fmi2OK;
}

/* ---- Co-Simulation --------------------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    instance *c = component;
    char reason[MODEL_REASON], time[32];
    int done;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (wrong_interface(c, "fmi2DoStep", fmi2CoSimulation) || out_of_sequence(c, "fmi2DoStep", STEP_COMPLETE))
        return fmi2Error;
#ifdef MODEL_TIMED
    model_set_time(c->data, currentCommunicationPoint);
#endif
    done = model_do_step(c->data, communicationStepSize, reason CACHE(c));
    if (done < 0) {
        model_repr(currentCommunicationPoint, time);
        log_message(c, fmi2Discard, 0, "step at t = %s s refused: %s", time, reason);
        c->state = STEP_FAILED;
        return fmi2Discard;
    }
    if (done > 0) log_message(c, fmi2Warning, 0, "%s", reason);  /* stepped, with the model's warning */
    c->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return refuse(c, "fmi2CancelStep", "the FMU steps synchronously: there is no step to cancel");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse(c, "fmi2SetRealInputDerivatives", "not provided (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse(c, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder is 0)");
}

static fmi2Status no_status(instance *c, const char *function) {
    log_message(c, fmi2Discard, 0, "%s: the FMU steps synchronously: no asynchronous status", function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetStatus");
}

/* The two statuses FMI 2.0 defines for a synchronous slave (section 4.2.3), answered once the instance has
 * stepped or refused a step: whether it wants the simulation to end, and where its last good step ended. */
static int status_refused(instance *c, const char *function, const void *value) {
    if (wrong_interface(c, function, fmi2CoSimulation) || out_of_sequence(c, function, STEP_COMPLETE | STEP_FAILED))
        return 1;
    if (value) return 0;
    refuse(c, function, "the value's pointer is NULL");
    return 1;
}

fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    instance *c = component;
    if (s != fmi2LastSuccessfulTime) return no_status(c, "fmi2GetRealStatus");
    if (status_refused(c, "fmi2GetRealStatus", value)) return fmi2Error;
    *value = c->time;  /* the end of the last step that succeeded (doStep moves it only on success) */
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    instance *c = component;
    if (s != fmi2Terminated) return no_status(c, "fmi2GetBooleanStatus");
    if (status_refused(c, "fmi2GetBooleanStatus", value)) return fmi2Error;
    *value = c->state == STEP_FAILED;  /* a refused step cannot be retried from here: terminate */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return no_status(c, "fmi2GetStringStatus");
}

#ifdef MODEL_CO_SIMULATION_ONLY
/* no continuous states: never called (fmi2Instantiate refuses Model Exchange), defined once here for every
 * such model */
void model_get_states(const model_data *m, double x[]) { (void)m; (void)x; }
void model_set_states(model_data *m, const double x[]) { (void)m; (void)x; }
int model_derivatives(model_data *m, double dx[], char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT) {
    (void)m; (void)dx;
#ifdef MODEL_CACHED
    (void)cache;
#endif
    snprintf(reason, MODEL_REASON, "no Model Exchange: the model has no continuous states");
    return -1;
}
#endif
