/* The native plant's sensor suite: the C counterpart of fmu_plant.sensors, step for step (see there for the
 * model: a first-order lag, sampling, bias and white noise per channel, splitmix64 with Box-Muller). */
#ifndef PLANT_SENSORS_H
#define PLANT_SENSORS_H

#include <stdint.h>

/* fmu_plant.sensors.CHANNELS: V, h, h_dot, V_dot, h_ddot */
#define PLANT_CHANNELS 5

/* fmu_plant.sensors.Sensors */
typedef struct {
    double noise[PLANT_CHANNELS], bias[PLANT_CHANNELS], lag[PLANT_CHANNELS], sample_period[PLANT_CHANNELS];
    double seed;
} plant_sensors;

/* fmu_plant.sensors.SensorSuite: plain data, so an FMU state copies it */
typedef struct {
    plant_sensors sensors;
    int active[PLANT_CHANNELS];          /* the channel does not read its true signal exactly: it reads held */
    double start;                        /* [s] */
    double previous[PLANT_CHANNELS];     /* the true values at the last communication point */
    double lagged[PLANT_CHANNELS];       /* the lags' outputs there */
    double held[PLANT_CHANNELS];         /* the samples held */
    double next_sample[PLANT_CHANNELS];  /* n of the next sample instant start + n T (a whole number) */
    uint64_t streams[PLANT_CHANNELS];    /* each channel's generator counter */
} plant_sensor_suite;

/* Sensors.check: 0, or -1 with the reason (room for 512 characters). */
int plant_sensors_check(const plant_sensors *s, char *reason);

/* the channels' true values (V, h, h_dot, V_dot, h_ddot) of the state x and its ten outputs (true_signals) */
void plant_true_signals(const double x[7], const double outputs[10], double truth[PLANT_CHANNELS]);

/* SensorSuite(sensors, time, truth); any_active: whether a channel is active (Sensors.active) */
void plant_sensors_start(plant_sensor_suite *suite, const plant_sensors *s, double time,
                         const double truth[PLANT_CHANNELS]);
int plant_sensors_any_active(const plant_sensors *s);

/* SensorSuite.advance: the communication point time [s], dt [s] after the last, with the true values truth */
void plant_sensors_advance(plant_sensor_suite *suite, double time, double dt, const double truth[PLANT_CHANNELS]);

#endif
