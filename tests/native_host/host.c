/* A small FMI 2.0 Co-Simulation host in C, one source for Linux (dlopen) and Windows (LoadLibrary): how a C
 * host, with no Python anywhere, runs a native FMU's binary (tests/test_native_windows.py runs it under wine).
 *
 *   host BINARY GUID STEP STEPS INPUTS.csv OUTPUT_VR[,OUTPUT_VR...]
 *
 * INPUTS.csv: a header line of the inputs' value references (e.g. "35,36"), then one line per communication
 * step of the inputs' values, held over the step (the last line holds to the end). Prints CSV to stdout: a
 * header "time,<vr>...", then the outputs at t = 0 and after each of the STEPS steps of STEP seconds, with 17
 * significant digits (every double read back exactly). The FMU's messages go to stderr; exit 1 on any failure,
 * 2 on bad arguments. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#include "library.h"

#define MAX_VARIABLES 64
#define LINE 4096

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)environment;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

/* comma-separated unsigned integers or doubles of `text` into `out` (at most MAX_VARIABLES); their count */
static size_t parse_references(char *text, fmi2ValueReference *out) {
    size_t n = 0;
    char *token;
    for (token = strtok(text, ",\r\n"); token != NULL && n < MAX_VARIABLES; token = strtok(NULL, ",\r\n"))
        out[n++] = (fmi2ValueReference)strtoul(token, NULL, 10);
    return n;
}

static size_t parse_values(char *text, double *out) {
    size_t n = 0;
    char *token;
    for (token = strtok(text, ",\r\n"); token != NULL && n < MAX_VARIABLES; token = strtok(NULL, ",\r\n"))
        out[n++] = strtod(token, NULL);
    return n;
}

static void print_row(double time, const fmi2Real *values, size_t n) {
    size_t i;
    printf("%.17g", time);
    for (i = 0; i < n; i++) printf(",%.17g", values[i]);
    printf("\n");
}

#define LOAD(TYPE, NAME)                                                                                         \
    TYPE *NAME = (TYPE *)(size_t)symbol(lib, #NAME);                                                             \
    if (NAME == NULL) { fprintf(stderr, "host: %s not exported by %s\n", #NAME, argv[1]); return 1; }

int main(int argc, char **argv) {
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference inputs[MAX_VARIABLES], outputs[MAX_VARIABLES];
    double values[MAX_VARIABLES];
    fmi2Real out[MAX_VARIABLES];
    size_t n_inputs, n_outputs, i;
    char line[LINE];
    long steps, k;
    double step, time = 0.0;
    FILE *csv;
    library lib;
    fmi2Component c;
    if (argc != 7) {
        fprintf(stderr, "usage: host BINARY GUID STEP STEPS INPUTS.csv OUTPUT_VR[,OUTPUT_VR...]\n");
        return 2;
    }
    step = strtod(argv[3], NULL);
    steps = strtol(argv[4], NULL, 10);
    csv = fopen(argv[5], "r");
    if (!(step > 0) || steps < 0 || csv == NULL || fgets(line, sizeof line, csv) == NULL) {
        fprintf(stderr, "host: bad step, step count or inputs file %s\n", argv[5]);
        return 2;
    }
    n_inputs = parse_references(line, inputs);
    n_outputs = parse_references(argv[6], outputs);
    lib = open_library(argv[1]);
    if (lib == NULL) { fprintf(stderr, "host: cannot load %s\n", argv[1]); return 1; }
    {
        LOAD(fmi2InstantiateTYPE, fmi2Instantiate)
        LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
        LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
        LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode)
        LOAD(fmi2SetRealTYPE, fmi2SetReal)
        LOAD(fmi2GetRealTYPE, fmi2GetReal)
        LOAD(fmi2DoStepTYPE, fmi2DoStep)
        LOAD(fmi2TerminateTYPE, fmi2Terminate)
        LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance)
        c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
        if (c == NULL) { fprintf(stderr, "host: fmi2Instantiate failed\n"); return 1; }
        if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
            fmi2EnterInitializationMode(c) > fmi2Warning || fmi2ExitInitializationMode(c) > fmi2Warning ||
            fmi2GetReal(c, outputs, n_outputs, out) > fmi2Warning) {
            fprintf(stderr, "host: initialization failed\n");
            return 1;
        }
        printf("time");
        for (i = 0; i < n_outputs; i++) printf(",%u", (unsigned)outputs[i]);
        printf("\n");
        print_row(time, out, n_outputs);
        for (k = 0; k < steps; k++) {
            if (fgets(line, sizeof line, csv) != NULL && parse_values(line, values) == n_inputs &&
                fmi2SetReal(c, inputs, n_inputs, values) > fmi2Warning) {
                fprintf(stderr, "host: fmi2SetReal failed at step %ld\n", k);
                return 1;
            }
            if (fmi2DoStep(c, time, step, fmi2True) > fmi2Warning ||
                fmi2GetReal(c, outputs, n_outputs, out) > fmi2Warning) {
                fprintf(stderr, "host: step %ld failed\n", k);
                return 1;
            }
            time = (double)(k + 1) * step;
            print_row(time, out, n_outputs);
        }
        fmi2Terminate(c);
        fmi2FreeInstance(c);
    }
    fclose(csv);
    close_library(lib);
    return 0;
}
