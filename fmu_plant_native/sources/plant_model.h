/* The native plant's core: the C counterpart of fmu_plant.configuration, trim, simulation and actuators.
 *
 * No FMI here (plant_fmi2.c puts it on the FMI layer of fmu_native/). The equations are the generated ones
 * (plant_equations_generated.c, from the sympy derivation of fmu_plant.dynamics.rates);
 * this file only checks parameters, trims, steps RK4 and checks the envelope, in the same
 * order and with the same messages as the Python core, so that the two plants agree to
 * rounding and refuse the same things for the same reasons. */
#ifndef PLANT_MODEL_H
#define PLANT_MODEL_H

#include <stddef.h>
#include "plant_equations_generated.h"
#include "plant_sensors.h"

/* fmu_plant.actuators.Actuators */
typedef struct {
    double elevator_limit, elevator_rate_limit, throttle_min, throttle_max;
} plant_actuators;

/* fmu_plant.fault.ElevatorFault */
typedef struct {
    double time;    /* [s] from when c_e is factor times the vehicle's */
    double factor;  /* [-] 1: no fault */
} plant_fault;

/* fmu_plant.configuration.PlantConfiguration; the field names are the Python record's paths */
typedef struct {
    plant_vehicle vehicle;
    double coefficient_set;     /* the index of the set (an FMI Integer) */
    double trim_mach, trim_altitude;
    double initial_offset[7];
    double alpha_limit, max_substep;
    plant_actuators actuators;
    plant_sensors sensors;
    plant_fault fault;
} plant_configuration;

/* fmu_plant.trim.TrimPoint without the residual */
typedef struct {
    double state[7];   /* (V, gamma, h, alpha, q, beta, beta_dot) */
    double inputs[2];  /* (beta_c, delta_e) */
} plant_trim_point;

/* fmu_plant.simulation.PlantSimulation: plain data (no pointers), so an FMU state is a copy of it */
typedef struct {
    plant_configuration config;
    double state[7];
    double elevator;   /* the applied deflection [rad] */
    double throttle;   /* the applied throttle command [-] */
    double time;       /* [s]: the start time plus the steps taken (a running sum, as in Python) */
    int sensing;       /* a sensor channel is active: the suite is kept (PlantSimulation.sensors is not None) */
    plant_sensor_suite sensors;
} plant_simulation;

/* room for any reason the core gives */
#define PLANT_REASON 512
/* most substeps one communication step may take (as fmu_plant.simulation.MAX_SUBSTEPS): a longer step is refused */
#define PLANT_MAX_SUBSTEPS 1e9

/* The trim and the simulation at trim + offset from time [s] on (PlantConfiguration.start); 0, or -1 with the
 * reason. */
int plant_start(const plant_configuration *config, double time, plant_trim_point *point, plant_simulation *sim,
                char reason[PLANT_REASON]);

/* One communication step of dt [s], inputs held (PlantSimulation.step, the inputs already finite):
 * 0, or -1 with the reason and the simulation unchanged. */
int plant_step(plant_simulation *sim, double beta_c, double delta_e, double dt, char reason[PLANT_REASON]);

/* 0 where x is inside the model's validity, else -1 with the reason (PlantSimulation._check_envelope). */
int plant_check_envelope(const plant_simulation *sim, const double x[7], char reason[PLANT_REASON]);

/* The sensor channel's reading at the current point (PlantSimulation.measured). */
double plant_measured(const plant_simulation *sim, int channel);

/* The ten outputs beyond the state at x (fmu_plant.derivatives.outputs). */
void plant_outputs(const plant_simulation *sim, const double x[7], double out[10]);

/* dx/dt at x with the applied inputs (throttle, elevator). */
void plant_rates(const plant_simulation *sim, const double x[7], double throttle, double elevator, double out[7]);

/* The command the engine receives, and the deflection the elevator takes without its rate limit. */
double plant_applied_throttle(const plant_actuators *actuators, double command);
double plant_clipped_elevator(const plant_actuators *actuators, double command);

#endif
