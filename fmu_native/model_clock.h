/* The time of a model whose values are functions of time (MODEL_TIMED, fmi2_model.h), kept as the Python reference
 * generators keep it (fmu_reference/adapter.py): while the master steps on a fixed grid (every step from t0 + n h
 * with the same h, up to the last bits of the master's own representation of time) the time after a step is
 * t0 + (n + 1) h, the number our master and the direct loop compute; otherwise the step's communication point + its
 * size. Header-only (static inline): the native reference generators' model files share it, and an FMU's list of
 * sources stays the model's own. A model keeps a model_clock in its model_data (plain data, zeroed by the layer). */
#ifndef MODEL_CLOCK_H
#define MODEL_CLOCK_H

#include <math.h>
#include <stdio.h>
#include "fmi2_model.h"
#include "model_repr.h"

typedef struct {
    int initialized;                     /* model_set_time gives the start time before, a step's point after */
    double start_time, time, point;      /* [s]; point: the communication point of the step to come */
    int on_grid;                         /* the master keeps the fixed grid of step grid_step ... */
    double grid_step;                    /* [s] */
    double grid_steps;                   /* ... and has taken grid_steps steps of it (an integer, exact) */
} model_clock;

/* model_set_time: the start time (fmi2SetupExperiment), then each step's communication point */
static inline void clock_set_time(model_clock *c, double time) {
    if (c->initialized) {
        c->point = time;
    } else {
        c->start_time = time;
    }
}

/* at initialization: the time is the start time, off any grid */
static inline void clock_start(model_clock *c) {
    c->time = c->start_time;
    c->on_grid = 0;
}

/* adapter._close: equal but for how masters represent t0 + n h (1e-6 of a step is far below any real offset) */
static inline int clock_close(double a, double b, double scale) { return fabs(a - b) <= 1e-6 * fabs(scale); }

/* ReferenceGenerator.step: the time after a step of dt [s] from the point clock_set_time gave; 0, or -1 with the
 * reason (a step or point that is not finite) and the clock unchanged */
static inline int clock_step(model_clock *c, double dt, char reason[MODEL_REASON]) {
    double h = c->on_grid ? c->grid_step : dt, steps = c->on_grid ? c->grid_steps : 0.0;
    char text[32];
    if (!(dt > 0.0 && dt < INFINITY)) {
        model_repr(dt, text);
        snprintf(reason, MODEL_REASON, "the communication step %s s must be finite and > 0", text);
        return -1;
    }
    if (!isfinite(c->point)) {
        model_repr(c->point, text);
        snprintf(reason, MODEL_REASON, "the communication point %s s is not finite", text);
        return -1;
    }
    if (clock_close(dt, h, h) && clock_close(c->point, c->start_time + steps * h, h) && (c->on_grid || steps == 0.0)) {
        c->on_grid = 1;
        c->grid_step = h;
        c->grid_steps = steps + 1.0;
        c->time = c->start_time + (steps + 1.0) * h;
    } else {
        c->on_grid = 0;  /* off the fixed grid: from now on the master's own times */
        c->time = c->point + dt;
    }
    return 0;
}

/* a restored clock must be one a run could have reached: finite times, a grid of a step > 0 and a whole number of
 * steps; 0, or -1 with the reason */
static inline int clock_restore_check(const model_clock *c, char reason[MODEL_REASON]) {
    if (!isfinite(c->start_time) || !isfinite(c->time)) {
        snprintf(reason, MODEL_REASON, "its time is not finite");
        return -1;
    }
    if (c->on_grid && !(c->grid_step > 0.0 && c->grid_step < INFINITY && c->grid_steps >= 1.0 &&
                        c->grid_steps == floor(c->grid_steps))) {
        snprintf(reason, MODEL_REASON, "its fixed grid is not a whole number of steps of a size > 0");
        return -1;
    }
    return 0;
}

#endif
