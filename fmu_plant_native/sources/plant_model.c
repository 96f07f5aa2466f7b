/* The native plant's core (see plant_model.h): each function is the Python one it names, step for step. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "model_repr.h"
#include "plant_model.h"

static const char *const STATE_NAMES[7] = {"V", "gamma", "h", "alpha", "q", "beta", "beta_dot"};
static const double TRIM_FIRST[3] = TRIM_FIRST_GUESS;
static const int TRIM_ROWS[3] = TRIM_RESIDUAL_ROWS;
static const char *const VEHICLE_NAMES[12] = {"mass", "pitch_inertia", "reference_area", "mean_chord",
    "elevator_effectiveness", "engine_damping", "engine_frequency", "density_factor", "lift_factor", "drag_factor",
    "moment_factor", "thrust_factor"};

static const plant_equations *equations(const plant_simulation *sim) {
    return &PLANT_EQUATIONS[(int)sim->config.coefficient_set];
}

double plant_applied_throttle(const plant_actuators *a, double command) {
    return fmin(fmax(command, a->throttle_min), a->throttle_max);
}

double plant_clipped_elevator(const plant_actuators *a, double command) {
    return fmin(fmax(command, -a->elevator_limit), a->elevator_limit);
}

/* fmu_plant.actuators.moved_elevator */
static double moved_elevator(const plant_actuators *a, double position, double command, double dt) {
    double target = plant_clipped_elevator(a, command), reach = a->elevator_rate_limit * dt;
    return fmin(fmax(target, position - reach), position + reach);
}

/* VehicleParameters.check */
static int check_vehicle(const plant_vehicle *v, char *reason) {
    const double *values = &v->mass;  /* twelve doubles in VEHICLE_NAMES' order */
    char text[32];
    int k;
    for (k = 0; k < 12; k++) {
        int damping = strcmp(VEHICLE_NAMES[k], "engine_damping") == 0;  /* an undamped engine is a model too */
        if (!(isfinite(values[k]) && (damping ? values[k] >= 0.0 : values[k] > 0.0))) {
            model_repr(values[k], text);
            snprintf(reason, PLANT_REASON, "%s = %s must be finite and %s", VEHICLE_NAMES[k], text,
                     damping ? ">= 0" : "> 0");
            return -1;
        }
    }
    return 0;
}

/* Actuators.check */
static int check_actuators(const plant_actuators *a, char *reason) {
    static const char *const names[4] = {"elevator_limit", "elevator_rate_limit", "throttle_min", "throttle_max"};
    const double *values = &a->elevator_limit;
    char text[32], other[32];
    int k;
    for (k = 0; k < 4; k++) {
        model_repr(values[k], text);
        if (!isfinite(values[k])) {
            snprintf(reason, PLANT_REASON, "%s = %s must be finite", names[k], text);
            return -1;
        }
        if (k < 2 && !(values[k] > 0)) {
            snprintf(reason, PLANT_REASON, "%s = %s must be > 0", names[k], text);
            return -1;
        }
    }
    if (!(0.0 <= a->throttle_min && a->throttle_min < a->throttle_max)) {
        model_repr(a->throttle_min, text);
        model_repr(a->throttle_max, other);
        snprintf(reason, PLANT_REASON, "throttle range [%s, %s] must satisfy 0 <= throttle_min < throttle_max",
                 text, other);
        return -1;
    }
    return 0;
}

/* the trim's condition and its residual (V', gamma', q') of the unknowns (alpha, beta, delta_e) */
static void trim_condition(double speed, double altitude, const double unknowns[3], double x[7], double u[2]) {
    x[0] = speed; x[1] = 0.0; x[2] = altitude; x[3] = unknowns[0]; x[4] = 0.0; x[5] = unknowns[1]; x[6] = 0.0;
    u[0] = unknowns[1]; u[1] = unknowns[2];
}

static void trim_residual(const plant_equations *eq, const plant_vehicle *p, double speed, double altitude,
                          const double unknowns[3], double left[3]) {
    double x[7], u[2], f[7];
    int r;
    trim_condition(speed, altitude, unknowns, x, u);
    eq->rates(x, u, p, f);
    for (r = 0; r < 3; r++) left[r] = f[TRIM_ROWS[r]];
}

static void trim_jacobian(const plant_equations *eq, const plant_vehicle *p, double speed, double altitude,
                          const double unknowns[3], double J[3][3]) {
    double x[7], u[2], d[63];
    int r;
    trim_condition(speed, altitude, unknowns, x, u);
    eq->jacobians(x, u, p, d);
    for (r = 0; r < 3; r++) {
        int row = TRIM_ROWS[r];
        J[r][0] = d[7 * row + 3];                        /* d/dalpha */
        J[r][1] = d[7 * row + 5] + d[49 + 2 * row + 0];  /* d/dbeta: beta_c = beta at trim */
        J[r][2] = d[49 + 2 * row + 1];                   /* d/ddelta_e */
    }
}

static double largest(const double v[3]) {
    return fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
}

/* J s = b by Gaussian elimination with partial pivoting (LAPACK's dgesv, as np.linalg.solve); -1: singular */
static int solve3(double J[3][3], const double b[3], double s[3]) {
    double a[3][4];
    int i, j, k;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) a[i][j] = J[i][j];
        a[i][3] = b[i];
    }
    for (k = 0; k < 3; k++) {
        int pivot = k;
        for (i = k + 1; i < 3; i++) if (fabs(a[i][k]) > fabs(a[pivot][k])) pivot = i;
        if (a[pivot][k] == 0.0) return -1;
        if (pivot != k) for (j = 0; j < 4; j++) { double t = a[k][j]; a[k][j] = a[pivot][j]; a[pivot][j] = t; }
        for (i = k + 1; i < 3; i++) {
            double factor = a[i][k] / a[k][k];
            for (j = k; j < 4; j++) a[i][j] -= factor * a[k][j];
        }
    }
    for (i = 2; i >= 0; i--) {
        double sum = a[i][3];
        for (j = i + 1; j < 3; j++) sum -= a[i][j] * s[j];
        s[i] = sum / a[i][i];
    }
    return 0;
}

/* fmu_plant.trim.trim: damped Newton from the often-quoted trim */
static int trim(const plant_configuration *c, plant_trim_point *point, char *reason) {
    const plant_equations *eq = &PLANT_EQUATIONS[(int)c->coefficient_set];
    double mach = c->trim_mach, altitude = c->trim_altitude, speed, unknowns[3], left[3], J[3][3], step[3];
    char a[32], b[32], r0[32], r1[32], r2[32], t[32];
    int iteration, halving, k;
    model_repr(mach, a);
    model_repr(altitude, b);
    if (!(isfinite(mach) && mach > 0)) {
        snprintf(reason, PLANT_REASON, "trim Mach = %s must be finite and > 0", a);
        return -1;
    }
    if (!(isfinite(altitude) && altitude >= 0)) {
        snprintf(reason, PLANT_REASON, "trim altitude = %s ft must be finite and >= 0", b);
        return -1;
    }
    speed = mach * plant_speed_of_sound(altitude);
    for (k = 0; k < 3; k++) unknowns[k] = TRIM_FIRST[k];
    trim_residual(eq, &c->vehicle, speed, altitude, unknowns, left);
    for (iteration = 0; iteration < TRIM_MAX_ITERATIONS; iteration++) {
        double size = largest(left);
        if (!(size > TRIM_CONVERGED)) break;
        trim_jacobian(eq, &c->vehicle, speed, altitude, unknowns, J);
        if (solve3(J, left, step) != 0) break;  /* a singular Jacobian: no trim near here (reported below) */
        for (halving = 0; halving < TRIM_HALVINGS; halving++) {  /* the first step that reduces the residual */
            double candidate[3], candidate_left[3];
            for (k = 0; k < 3; k++) candidate[k] = unknowns[k] - step[k];
            trim_residual(eq, &c->vehicle, speed, altitude, candidate, candidate_left);
            if (largest(candidate_left) < size) {
                for (k = 0; k < 3; k++) { unknowns[k] = candidate[k]; left[k] = candidate_left[k]; }
                break;
            }
            for (k = 0; k < 3; k++) step[k] = 0.5 * step[k];
        }
        if (halving == TRIM_HALVINGS) break;  /* no step reduces the residual any more: as close as rounding allows */
    }
    if (!(largest(left) <= TRIM_TOLERANCE)) {
        model_repr(left[0], r0); model_repr(left[1], r1); model_repr(left[2], r2); model_repr(TRIM_TOLERANCE, t);
        snprintf(reason, PLANT_REASON, "no trim at Mach %s, %s ft: Newton's method left the residual [%s, %s, %s] "
                 "(|V'|, |gamma'|, |q'| must be <= %s)", a, b, r0, r1, r2, t);
        return -1;
    }
    trim_condition(speed, altitude, unknowns, point->state, point->inputs);
    return 0;
}

int plant_check_envelope(const plant_simulation *sim, const double x[7], char reason[PLANT_REASON]) {
    char v[32], limit[32];
    int k;
    for (k = 0; k < 7; k++) {
        if (!isfinite(x[k])) {
            model_repr(x[k], v);
            snprintf(reason, PLANT_REASON, "state %s = %s is not finite", STATE_NAMES[k], v);
            return -1;
        }
    }
    if (x[0] <= 0.0) {
        model_repr(x[0], v);
        snprintf(reason, PLANT_REASON, "V = %s ft/s must be > 0", v);
        return -1;
    }
    if (x[2] < 0.0) {
        model_repr(x[2], v);
        snprintf(reason, PLANT_REASON, "h = %s ft is below ground (h >= 0)", v);
        return -1;
    }
    if (fabs(x[3]) > sim->config.alpha_limit) {
        model_repr(x[3], v);
        model_repr(sim->config.alpha_limit, limit);
        snprintf(reason, PLANT_REASON, "alpha = %s rad is beyond the limit |alpha| <= %s rad", v, limit);
        return -1;
    }
    return 0;
}

/* ElevatorFault.check */
static int check_fault(const plant_fault *f, char *reason) {
    char text[32];
    if (!(isfinite(f->time) && f->time >= 0.0)) {
        model_repr(f->time, text);
        snprintf(reason, PLANT_REASON, "elevator_fault_time = %s s must be finite and >= 0", text);
        return -1;
    }
    if (!(isfinite(f->factor) && f->factor >= 0.0 && f->factor <= 1.0)) {
        model_repr(f->factor, text);
        snprintf(reason, PLANT_REASON, "elevator_fault_factor = %s must be finite and in [0, 1]", text);
        return -1;
    }
    return 0;
}

/* the sensor channels' true values at the present state (PlantSimulation._true_signals) */
static void true_signals(const plant_simulation *sim, double truth[PLANT_CHANNELS]) {
    double out[10];
    plant_outputs(sim, sim->state, out);
    plant_true_signals(sim->state, out, truth);
}

int plant_start(const plant_configuration *c, double time, plant_trim_point *point, plant_simulation *sim,
                char reason[PLANT_REASON]) {
    static const char *const numerics[2] = {"alpha_limit", "max_substep"};
    double numeric[2];
    char a[32], b[32], t[32];
    int k;
    if (!(c->coefficient_set >= 0 && c->coefficient_set < PLANT_COEFFICIENT_SETS)) {
        snprintf(reason, PLANT_REASON, "coefficient_set = %.0f is not one of 0..%d", c->coefficient_set,
                 PLANT_COEFFICIENT_SETS - 1);
        return -1;
    }
    if (check_vehicle(&c->vehicle, reason) || trim(c, point, reason) || check_actuators(&c->actuators, reason))
        return -1;
    if (!(c->actuators.throttle_min <= point->inputs[0] && point->inputs[0] <= c->actuators.throttle_max)) {
        model_repr(point->inputs[0], t);
        model_repr(c->actuators.throttle_min, a);
        model_repr(c->actuators.throttle_max, b);
        snprintf(reason, PLANT_REASON, "the trim's throttle command %s is outside [throttle_min, throttle_max] = "
                 "[%s, %s]", t, a, b);
        return -1;
    }
    if (plant_sensors_check(&c->sensors, reason)) return -1;
    if (!(fabs(point->inputs[1]) <= c->actuators.elevator_limit)) {
        model_repr(point->inputs[1], t);
        model_repr(c->actuators.elevator_limit, a);
        snprintf(reason, PLANT_REASON, "initial elevator deflection %s rad is beyond elevator_limit = %s rad", t, a);
        return -1;
    }
    numeric[0] = c->alpha_limit;
    numeric[1] = c->max_substep;
    for (k = 0; k < 2; k++) {
        if (!(isfinite(numeric[k]) && numeric[k] > 0)) {
            model_repr(numeric[k], t);
            snprintf(reason, PLANT_REASON, "%s = %s must be finite and > 0", numerics[k], t);
            return -1;
        }
    }
    if (check_fault(&c->fault, reason)) return -1;
    if (!isfinite(time)) {
        model_repr(time, t);
        snprintf(reason, PLANT_REASON, "start time = %s s is not finite", t);
        return -1;
    }
    sim->config = *c;
    sim->time = time;
    for (k = 0; k < 7; k++) sim->state[k] = point->state[k] + c->initial_offset[k];
    if (plant_check_envelope(sim, sim->state, reason)) {  /* the reason, prefixed in place */
        static const char prefix[] = "initial state: ";
        reason[PLANT_REASON - sizeof prefix] = '\0';
        memmove(reason + sizeof prefix - 1, reason, strlen(reason) + 1);
        memcpy(reason, prefix, sizeof prefix - 1);
        return -1;
    }
    sim->elevator = point->inputs[1];
    sim->throttle = plant_applied_throttle(&c->actuators, sim->state[5]);
    sim->sensing = plant_sensors_any_active(&c->sensors);
    if (sim->sensing) {
        double truth[PLANT_CHANNELS];
        true_signals(sim, truth);
        plant_sensors_start(&sim->sensors, &c->sensors, time, truth);
    }
    return 0;
}

double plant_measured(const plant_simulation *sim, int channel) {
    double truth[PLANT_CHANNELS];
    if (sim->sensing && sim->sensors.active[channel]) return sim->sensors.held[channel];
    if (channel < 2) return sim->state[channel == 0 ? 0 : 2];  /* V, h: states, no outputs to evaluate */
    true_signals(sim, truth);
    return truth[channel];
}

void plant_rates(const plant_simulation *sim, const double x[7], double throttle, double elevator, double out[7]) {
    double u[2];
    u[0] = throttle;
    u[1] = elevator;
    equations(sim)->rates(x, u, &sim->config.vehicle, out);
}

/* fmu_plant.simulation.rk4_step, in the same order of operations, for vehicle p */
static void rk4_step(const plant_simulation *sim, const plant_vehicle *p, double x[7], const double u[2], double dt) {
    void (*rates)(const double *, const double *, const plant_vehicle *, double *) = equations(sim)->rates;
    double k1[7], k2[7], k3[7], k4[7], stage[7], half = 0.5 * dt, sixth = dt / 6.0;
    int i;
    rates(x, u, p, k1);
    for (i = 0; i < 7; i++) stage[i] = x[i] + half * k1[i];
    rates(stage, u, p, k2);
    for (i = 0; i < 7; i++) stage[i] = x[i] + half * k2[i];
    rates(stage, u, p, k3);
    for (i = 0; i < 7; i++) stage[i] = x[i] + dt * k3[i];
    rates(stage, u, p, k4);
    for (i = 0; i < 7; i++) x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

int plant_step(plant_simulation *sim, double beta_c, double delta_e, double dt, char reason[PLANT_REASON]) {
    double x[7], u[2], h, elevator = sim->elevator, start = sim->time, end = sim->time + dt, fault_time,
           lengths[2];
    const plant_vehicle *vehicles[2];
    plant_vehicle faulty = sim->config.vehicle;  /* ElevatorFault.faulty */
    long substeps, k;
    int parts, part;
    char text[32];
    if (!(isfinite(dt) && dt > 0)) {
        model_repr(dt, text);
        snprintf(reason, PLANT_REASON, "step size = %s s must be finite and > 0", text);
        return -1;
    }
    if (dt > PLANT_MAX_SUBSTEPS * sim->config.max_substep) {
        char limit[32];
        model_repr(dt, text);
        model_repr(sim->config.max_substep, limit);
        snprintf(reason, PLANT_REASON, "step size = %s s needs more than 1e+09 substeps of max_substep = %s s", text,
                 limit);
        return -1;
    }
    /* PlantSimulation.step: a factor of 1 is no fault and never cuts a step; a fault starting within the step is
       a substep boundary, the nominal vehicle before it and the faulty one from it on */
    faulty.elevator_effectiveness = sim->config.vehicle.elevator_effectiveness * sim->config.fault.factor;
    fault_time = sim->config.fault.factor != 1.0 ? sim->config.fault.time : INFINITY;
    if (start < fault_time && fault_time < end) {
        parts = 2;
        lengths[0] = fault_time - start;
        vehicles[0] = &sim->config.vehicle;
        lengths[1] = end - fault_time;
        vehicles[1] = &faulty;
    } else {
        parts = 1;
        lengths[0] = dt;
        vehicles[0] = start < fault_time ? &sim->config.vehicle : &faulty;
    }
    memcpy(x, sim->state, sizeof x);
    u[0] = plant_applied_throttle(&sim->config.actuators, beta_c);
    for (part = 0; part < parts; part++) {
        /* equal substeps no longer than max_substep; the 1e-9 keeps length = n max_substep from rounding up to
           n + 1; a part far below max_substep is one substep (as in Python) */
        substeps = (long)ceil(lengths[part] / sim->config.max_substep - 1e-9);
        if (substeps < 1) substeps = 1;
        h = lengths[part] / substeps;
        for (k = 0; k < substeps; k++) {
            elevator = moved_elevator(&sim->config.actuators, elevator, delta_e, h);
            u[1] = elevator;
            rk4_step(sim, vehicles[part], x, u, h);
        }
    }
    if (plant_check_envelope(sim, x, reason)) return -1;
    memcpy(sim->state, x, sizeof x);
    sim->elevator = elevator;
    sim->throttle = u[0];
    sim->time = end;
    if (sim->sensing) {
        double truth[PLANT_CHANNELS];
        true_signals(sim, truth);
        plant_sensors_advance(&sim->sensors, end, dt, truth);
    }
    return 0;
}

void plant_outputs(const plant_simulation *sim, const double x[7], double out[10]) {
    equations(sim)->outputs(x, &sim->config.vehicle, out);
}
