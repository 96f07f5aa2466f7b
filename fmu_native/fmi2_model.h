/* The model interface of the generic FMI 2.0 layer (fmi2_functions.c): what a native model supplies.
 *
 * The layer does everything FMI (the calling sequence, logging, the checks of value references and
 * arguments, FMU states with their checked header and checksum, Co-Simulation and Model Exchange); a model
 * is a small C file that defines `struct model_data`, the description MODEL and the functions below, and
 * includes the layer at its end (`#include "fmi2_functions.c"`, so that one FMU is the model's sources plus
 * the layer, compiled together, and no model carries a copy of the wrapper).
 *
 * Its generated interface header gives the tables MODEL points to (names, causalities, types, start values,
 * nominals) and the value references. Rules the layer relies on:
 * - model_data is plain data (no pointers): the layer allocates it (zeroed), copies it into FMU states and
 *   frees it, so a model needs no allocation and no free of its own;
 * - every value (Real, Integer, Boolean) passes as a double: an Integer or a Boolean is exact in one;
 * - model_set_real is called only with a value the layer has checked: a parameter or an input of the right
 *   type, a parameter only before the end of initialization, an input only finite; a refused call changes
 *   nothing, because the layer checks every element before it sets any;
 * - a function that can fail returns 0, or -1 with a one-line reason in `reason` (MODEL_REASON characters
 *   at most); the layer logs it after the FMI function's name and answers fmi2Error (model_do_step and
 *   model_derivatives: fmi2Discard, the model's validity refusing the step or the point); model_do_step may
 *   also return 1: it stepped, and `reason` holds a warning the layer logs (the step answers fmi2OK). */

#ifndef FMI2_MODEL_H
#define FMI2_MODEL_H

#include <stddef.h>

/* room for any reason a model gives */
#define MODEL_REASON 512

/* A model that keeps work between calls (the controller's core: its arrays and grids, costly to remake every
 * step) defines MODEL_CACHED before it includes this header: the functions that compute (model_get_real,
 * model_enter_initialization, model_exit_initialization, model_do_step, model_derivatives) then take one more
 * argument, `void **cache`, the instance's cache slot. The layer owns the slot, the model its contents: the
 * model fills it when it needs it (NULL: nothing cached, remake it from model_data) and keeps model_data in step
 * with it, since FMU states copy model_data only; the layer empties it with model_cache_free (which takes NULL)
 * whenever model_data stops being what the cache was made from: a parameter set, fmi2Instantiate and fmi2Reset
 * (fresh start values), fmi2SetFMUstate (another state; fmi2DeSerializeFMUstate
 * only makes a state object, the instance keeps its data), fmi2FreeInstance. A model without MODEL_CACHED has
 * neither the argument nor the function. */
#ifdef MODEL_CACHED
#define MODEL_CACHE_ARGUMENT , void **cache
void model_cache_free(void *cache);
#else
#define MODEL_CACHE_ARGUMENT
#endif

typedef enum { MODEL_PARAMETER, MODEL_CALCULATED, MODEL_INPUT, MODEL_OUTPUT, MODEL_LOCAL } model_causality;
typedef enum { MODEL_REAL, MODEL_INTEGER, MODEL_BOOLEAN } model_type;
typedef enum { MODEL_MODEL_EXCHANGE, MODEL_CO_SIMULATION } model_interface;

/* the model's instance data, defined by the model file */
typedef struct model_data model_data;

/* what the layer needs to know of a model (its generated header holds the tables) */
typedef struct {
    const char *identifier;            /* the modelIdentifier */
    const char *guid;                  /* the model description's guid, braces included */
    unsigned variables;                /* value references are 0 .. variables - 1 */
    const char *const *names;          /* by value reference */
    const model_causality *causality;  /* by value reference */
    const model_type *type;            /* by value reference */
    size_t continuous_states;          /* 0: no Model Exchange state (a Co-Simulation-only model) */
    const double *nominals;            /* continuous_states nominal magnitudes */
    size_t data_size;                  /* sizeof(model_data) */
} model_description;

extern const model_description MODEL;

/* A fresh instance (fmi2Instantiate, fmi2Reset): start values, nothing computed yet. */
void model_instantiate(model_data *m, model_interface interface);

/* The value of variable vr (any causality, of any type as a double); computed ones may need the parameters'
 * consequences (a trim, ...): -1 with the reason when the parameters are invalid. */
int model_get_real(model_data *m, unsigned vr, double *value, char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT);

/* Store a parameter's or an input's value (checked by the layer, see above). */
void model_set_real(model_data *m, unsigned vr, double value);

/* fmi2EnterInitializationMode and fmi2ExitInitializationMode: 0, or -1 with the reason (the instance is then in
 * the error state: the parameters are invalid). */
int model_enter_initialization(model_data *m, char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT);
int model_exit_initialization(model_data *m, char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT);

/* One Co-Simulation step of dt [s] from the present inputs: 0, or -1 with the reason and the instance unchanged
 * (fmi2Discard, the step failed). */
int model_do_step(model_data *m, double dt, char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT);

/* Model Exchange (continuous_states > 0): the states, and their derivatives (-1 with the reason: the point is
 * outside the model's validity, fmi2Discard). */
void model_get_states(const model_data *m, double x[]);
void model_set_states(model_data *m, const double x[]);
int model_derivatives(model_data *m, double dx[], char reason[MODEL_REASON] MODEL_CACHE_ARGUMENT);

/* Whether the model data of a restored FMU state (its header and checksum already checked by the layer) is
 * one this model can go on from: the model's own checks (the parameters' as at initialization, the state's
 * validity): 0, or -1 with the reason (fmi2Error, the instance keeps its state). */
int model_state_restore_check(const model_data *candidate, char reason[MODEL_REASON]);

/* A model whose values are functions of time (the reference generator) defines MODEL_TIMED before it includes
 * this header and supplies this function too: the layer tells it the time, at fmi2SetupExperiment (the start
 * time) and at each fmi2DoStep before model_do_step (the step's communication point), so that it can keep its
 * own time as the Python FMU does (on a fixed grid, t0 + n h). A fresh instance's time is 0. */
#ifdef MODEL_TIMED
void model_set_time(model_data *m, double time);
#endif

/* A model without continuous states (Co-Simulation only: the layer refuses Model Exchange where
 * MODEL.continuous_states is 0) defines MODEL_CO_SIMULATION_ONLY before it includes this header: the layer then
 * supplies model_get_states, model_set_states and model_derivatives itself, which it never calls. */

#endif
