/* A closed loop of native FMUs in a C host, for the sanitizer test (tests/test_native_sanitizers.py): it runs
 * the FMUs' binaries together, wired output to input, then instantiates and frees each of them again and again,
 * through every call that allocates (instantiation, FMU states, their serialization), so that AddressSanitizer,
 * UndefinedBehaviorSanitizer and LeakSanitizer (or valgrind) see every path of the layer that owns memory.
 *
 *   loop_host STEP STEPS CYCLES LEAK N BINARY GUID [BINARY GUID ...] [TO:VR<FROM:VR ...]
 *
 * N FMUs (0-based indices in the wiring), each a binary and its GUID; a wiring "2:35<1:3" sets input 35 of FMU
 * 2 to output 3 of FMU 1 before every step. The loop: STEPS steps of STEP seconds, every FMU stepped from the same
 * time, an FMU state saved, serialized, deserialized and restored every 1000 steps; it prints the wired outputs'
 * last values. Then CYCLES cycles of each FMU: instantiate (once with a wrong GUID, refused), initialize, 10 steps,
 * state get/serialize/deserialize/set/free, terminate, reset, free. LEAK 1 leaves one FMU state unfreed (the
 * test's proof that a leak is reported). The FMUs' messages go to stderr; exit 1 on any failure, 2 on bad
 * arguments. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "library.h"
#include "fmi2Functions.h"

#define MAX_FMUS 8
#define MAX_WIRES 64

typedef struct {
    library library;
    const char *path, *guid;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *serialized_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} fmu;

typedef struct { int to, from; fmi2ValueReference to_vr, from_vr; } wire;

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)environment;
    if (status == fmi2OK || strcmp(name, "wrong") == 0) return;  /* the wrong GUID's refusal is expected */
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static void *load(fmu *f, const char *name, int *missing) {
    void *address = symbol(f->library, name);
    if (address == NULL) {
        fprintf(stderr, "loop_host: %s not exported by %s\n", name, f->path);
        *missing = 1;
    }
    return address;
}

static int open_fmu(fmu *f, const char *path, const char *guid) {
    int missing = 0;
    f->path = path;
    f->guid = guid;
    f->library = open_library(path);
    if (f->library == NULL) { fprintf(stderr, "loop_host: cannot load %s: %s\n", path, library_error()); return -1; }
#define LOAD(FIELD, NAME) *(void **)(&f->FIELD) = load(f, NAME, &missing)
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(free_instance, "fmi2FreeInstance");
    LOAD(setup, "fmi2SetupExperiment");
    LOAD(enter, "fmi2EnterInitializationMode");
    LOAD(exit_init, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(reset, "fmi2Reset");
    LOAD(get_real, "fmi2GetReal");
    LOAD(set_real, "fmi2SetReal");
    LOAD(do_step, "fmi2DoStep");
    LOAD(get_state, "fmi2GetFMUstate");
    LOAD(set_state, "fmi2SetFMUstate");
    LOAD(free_state, "fmi2FreeFMUstate");
    LOAD(serialized_size, "fmi2SerializedFMUstateSize");
    LOAD(serialize, "fmi2SerializeFMUstate");
    LOAD(deserialize, "fmi2DeSerializeFMUstate");
#undef LOAD
    return missing ? -1 : 0;
}

static int start(fmu *f) {
    f->c = f->instantiate("loop", fmi2CoSimulation, f->guid, "", &CALLBACKS, fmi2False, fmi2False);
    if (f->c == NULL) { fprintf(stderr, "loop_host: %s: fmi2Instantiate failed\n", f->path); return -1; }
    if (f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || f->enter(f->c) != fmi2OK ||
        f->exit_init(f->c) != fmi2OK) {
        fprintf(stderr, "loop_host: %s: initialization failed\n", f->path);
        return -1;
    }
    return 0;
}

/* get a state, serialize it, deserialize it into a second one, restore that, free both (LEAK: not the second) */
static int state_round_trip(fmu *f, int leak) {
    fmi2FMUstate saved = NULL, restored = NULL;
    size_t size = 0;
    char *bytes;
    int failed;
    if (f->get_state(f->c, &saved) != fmi2OK || f->serialized_size(f->c, saved, &size) != fmi2OK) return -1;
    bytes = malloc(size);
    failed = bytes == NULL || f->serialize(f->c, saved, bytes, size) != fmi2OK ||
             f->deserialize(f->c, bytes, size, &restored) != fmi2OK || f->set_state(f->c, restored) != fmi2OK;
    free(bytes);
    f->free_state(f->c, &saved);
    if (!leak) f->free_state(f->c, &restored);
    if (failed) fprintf(stderr, "loop_host: %s: the FMU state round trip failed\n", f->path);
    return failed ? -1 : 0;
}

static int parse_wire(const char *text, int n, wire *w) {
    unsigned to_vr, from_vr;
    if (sscanf(text, "%d:%u<%d:%u", &w->to, &to_vr, &w->from, &from_vr) != 4 || w->to < 0 || w->to >= n ||
        w->from < 0 || w->from >= n) return -1;
    w->to_vr = to_vr;
    w->from_vr = from_vr;
    return 0;
}

int main(int argc, char **argv) {
    fmu fmus[MAX_FMUS];
    wire wires[MAX_WIRES];
    double step, time = 0.0;
    long steps, cycles, k, cycle;
    int leak, n, n_wires, i, j, a;
    memset(fmus, 0, sizeof fmus);
    if (argc < 6) {
        fprintf(stderr, "usage: loop_host STEP STEPS CYCLES LEAK N BINARY GUID [BINARY GUID ...] [TO:VR<FROM:VR ...]\n");
        return 2;
    }
    step = strtod(argv[1], NULL);
    steps = strtol(argv[2], NULL, 10);
    cycles = strtol(argv[3], NULL, 10);
    leak = atoi(argv[4]);
    n = atoi(argv[5]);
    n_wires = argc - 6 - 2 * n;
    if (!(step > 0) || steps < 0 || cycles < 0 || n < 1 || n > MAX_FMUS || n_wires < 0 || n_wires > MAX_WIRES) {
        fprintf(stderr, "loop_host: bad arguments\n");
        return 2;
    }
    for (j = 0; j < n_wires; j++) {
        if (parse_wire(argv[6 + 2 * n + j], n, &wires[j]) != 0) {
            fprintf(stderr, "loop_host: bad wire %s\n", argv[6 + 2 * n + j]);
            return 2;
        }
    }
    for (i = 0; i < n; i++)
        if (open_fmu(&fmus[i], argv[6 + 2 * i], argv[7 + 2 * i]) != 0 || start(&fmus[i]) != 0) return 1;
    /* the loop */
    for (k = 0; k < steps; k++) {
        for (j = 0; j < n_wires; j++) {
            fmi2Real value;
            if (fmus[wires[j].from].get_real(fmus[wires[j].from].c, &wires[j].from_vr, 1, &value) != fmi2OK ||
                fmus[wires[j].to].set_real(fmus[wires[j].to].c, &wires[j].to_vr, 1, &value) != fmi2OK) {
                fprintf(stderr, "loop_host: wire %d failed at step %ld\n", j, k);
                return 1;
            }
        }
        for (i = 0; i < n; i++) {
            if (fmus[i].do_step(fmus[i].c, time, step, fmi2True) != fmi2OK) {
                fprintf(stderr, "loop_host: %s: step %ld at t = %.17g s failed\n", fmus[i].path, k, time);
                return 1;
            }
            if ((k + 1) % 1000 == 0 && state_round_trip(&fmus[i], 0) != 0) return 1;
        }
        time = (double)(k + 1) * step;
    }
    printf("time %.17g\n", time);
    for (j = 0; j < n_wires; j++) {
        fmi2Real value;
        fmus[wires[j].from].get_real(fmus[wires[j].from].c, &wires[j].from_vr, 1, &value);
        printf("%d:%u %.17g\n", wires[j].from, (unsigned)wires[j].from_vr, value);
    }
    for (i = 0; i < n; i++) {
        fmus[i].terminate(fmus[i].c);
        fmus[i].free_instance(fmus[i].c);
    }
    /* instantiate and free, again and again */
    for (cycle = 0; cycle < cycles; cycle++) {
        for (i = 0; i < n; i++) {
            fmu *f = &fmus[i];
            if (f->instantiate("wrong", fmi2CoSimulation, "{not-its-guid}", "", &CALLBACKS, fmi2False, fmi2False)
                != NULL) {
                fprintf(stderr, "loop_host: %s: a wrong GUID was accepted\n", f->path);
                return 1;
            }
            if (start(f) != 0) return 1;
            for (a = 0; a < 10; a++) {
                if (f->do_step(f->c, a * step, step, fmi2True) != fmi2OK) {
                    fprintf(stderr, "loop_host: %s: step failed in cycle %ld\n", f->path, cycle);
                    return 1;
                }
            }
            if (state_round_trip(f, leak && cycle == 0 && i == 0) != 0 || f->terminate(f->c) != fmi2OK ||
                f->reset(f->c) != fmi2OK) return 1;
            f->free_instance(f->c);
        }
    }
    /* the libraries stay loaded: LeakSanitizer reports at exit, and names the FMUs' functions only if they are */
    printf("cycles %ld\n", cycles);
    return 0;
}
