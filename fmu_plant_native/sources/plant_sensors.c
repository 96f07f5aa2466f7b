/* The native plant's sensor suite (see plant_sensors.h): each function is the Python one it names. */
#include <math.h>
#include <stdio.h>
#include "model_repr.h"
#include "plant_sensors.h"

static const char *const CHANNELS[PLANT_CHANNELS] = {"V", "h", "h_dot", "V_dot", "h_ddot"};
#define GAMMA UINT64_C(0x9E3779B97F4A7C15)
#define TWO_PI 6.283185307179586 /* 2.0 * math.pi */
#define INSTANT_SLACK 1e-6

/* _mix */
static uint64_t mix(uint64_t z) {
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* standard_normal: the draw, and the stream's counter moved on */
static double standard_normal(uint64_t *counter) {
    uint64_t first = *counter + GAMMA, second = first + GAMMA;
    double u1 = ((double)(mix(first) >> 11) + 1.0) * 0x1p-53, u2 = (double)(mix(second) >> 11) * 0x1p-53;
    *counter = second;
    return sqrt(-2.0 * log(u1)) * cos(TWO_PI * u2);
}

int plant_sensors_check(const plant_sensors *s, char *reason) {
    static const char *const fields[4] = {"noise", "bias", "lag", "sample_period"};
    const double *values[4];
    char text[32];
    int f, k;
    values[0] = s->noise;
    values[1] = s->bias;
    values[2] = s->lag;
    values[3] = s->sample_period;
    for (f = 0; f < 4; f++) {
        for (k = 0; k < PLANT_CHANNELS; k++) {
            double value = values[f][k];
            if (!(isfinite(value) && (f == 1 || value >= 0))) {
                model_repr(value, text);
                snprintf(reason, 512, "%s_%s = %s must be %s", CHANNELS[k], fields[f], text,
                         f == 1 ? "finite" : "finite and >= 0");
                return -1;
            }
        }
    }
    if (!(s->seed >= 0 && s->seed < 2147483648.0)) {  /* an FMI Integer: a whole number */
        snprintf(reason, 512, "noise seed = %.0f must be an integer in [0, 2^31)", s->seed);
        return -1;
    }
    return 0;
}

static int channel_active(const plant_sensors *s, int k) {
    return s->noise[k] != 0.0 || s->bias[k] != 0.0 || s->lag[k] != 0.0 || s->sample_period[k] != 0.0;
}

int plant_sensors_any_active(const plant_sensors *s) {
    int k;
    for (k = 0; k < PLANT_CHANNELS; k++)
        if (channel_active(s, k)) return 1;
    return 0;
}

void plant_true_signals(const double x[7], const double outputs[10], double truth[PLANT_CHANNELS]) {
    truth[0] = x[0];
    truth[1] = x[2];
    truth[2] = outputs[2];
    truth[3] = outputs[0];
    truth[4] = outputs[3];
}

/* SensorSuite._sample */
static void sample(plant_sensor_suite *suite, int k, double time) {
    const plant_sensors *s = &suite->sensors;
    double value = suite->lagged[k] + s->bias[k], period = s->sample_period[k];
    if (s->noise[k] != 0.0) value += s->noise[k] * standard_normal(&suite->streams[k]);
    suite->held[k] = value;
    suite->next_sample[k] = period != 0.0 ? floor((time - suite->start) / period + INSTANT_SLACK) + 1.0 : 0.0;
}

void plant_sensors_start(plant_sensor_suite *suite, const plant_sensors *s, double time,
                         const double truth[PLANT_CHANNELS]) {
    int k;
    suite->sensors = *s;
    suite->start = time;
    for (k = 0; k < PLANT_CHANNELS; k++) {
        suite->active[k] = channel_active(s, k);
        suite->previous[k] = suite->lagged[k] = suite->held[k] = truth[k];
        suite->next_sample[k] = 0.0;
        suite->streams[k] = mix(((uint64_t)s->seed << 3) | (uint64_t)k);  /* stream_start */
    }
    for (k = 0; k < PLANT_CHANNELS; k++)
        if (suite->active[k]) sample(suite, k, time);
}

void plant_sensors_advance(plant_sensor_suite *suite, double time, double dt, const double truth[PLANT_CHANNELS]) {
    const plant_sensors *s = &suite->sensors;
    int k;
    for (k = 0; k < PLANT_CHANNELS; k++) {
        double x0 = suite->previous[k], x1 = truth[k], tau = s->lag[k], period = s->sample_period[k];
        if (!suite->active[k]) continue;
        if (tau > 0.0) {
            double a = exp(-dt / tau);
            suite->lagged[k] = x1 + a * (suite->lagged[k] - x0) - (x1 - x0) * (tau * (1.0 - a) / dt);
        } else {
            suite->lagged[k] = x1;
        }
        if (period == 0.0 || time - suite->start >= (suite->next_sample[k] - INSTANT_SLACK) * period)
            sample(suite, k, time);
    }
    for (k = 0; k < PLANT_CHANNELS; k++) suite->previous[k] = truth[k];
}
