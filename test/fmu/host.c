/* A minimal FMI 2.0 co-simulation host in C, for the tests: no Python of its own.
 *
 *   host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE VR_IN(7) N_OUT VR_OUT(N_OUT) VALUE_IN(7)
 *
 * Loads the FMU's shared library, instantiates it, holds the seven inputs at the given values for
 * STEPS steps of STEP_SIZE from t = 0, and prints the outputs (one per line, %.17g).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%d] ", (int)status);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(name)                                                              \
    fmi2##name##TYPE *name = (fmi2##name##TYPE *)dlsym(lib, "fmi2" #name);     \
    if (!name) {                                                                \
        fprintf(stderr, "no fmi2" #name "\n");                                 \
        return 1;                                                               \
    }

int main(int argc, char **argv) {
    if (argc < 14) return 2;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        return 1;
    }
    LOAD(Instantiate) LOAD(SetupExperiment) LOAD(EnterInitializationMode) LOAD(ExitInitializationMode)
    LOAD(SetReal) LOAD(GetReal) LOAD(DoStep) LOAD(Terminate) LOAD(FreeInstance)
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference in[7], out[64];
    double u[7], y[64];
    for (int i = 0; i < 7; i++) in[i] = (fmi2ValueReference)atoi(argv[6 + i]);
    int n_out = atoi(argv[13]);
    if (n_out > 64 || argc != 14 + n_out + 7) return 2;
    for (int i = 0; i < n_out; i++) out[i] = (fmi2ValueReference)atoi(argv[14 + i]);
    for (int i = 0; i < 7; i++) u[i] = atof(argv[14 + n_out + i]);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = Instantiate("host", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    if (SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) return 1;
    if (EnterInitializationMode(c) > fmi2Warning || ExitInitializationMode(c) > fmi2Warning) return 1;
    for (int k = 0; k < steps; k++) {
        if (SetReal(c, in, 7, u) > fmi2Warning) return 1;
        if (DoStep(c, k * h, h, fmi2True) > fmi2Warning) {
            fprintf(stderr, "fmi2DoStep %d failed\n", k);
            return 1;
        }
    }
    if (GetReal(c, out, (size_t)n_out, y) > fmi2Warning) return 1;
    for (int i = 0; i < n_out; i++) printf("%.17g\n", y[i]);
    fflush(stdout);
    if (Terminate(c) > fmi2Warning) return 1;
    FreeInstance(c);
    /* Leave without running the library's destructors: pythonfmu 0.7.0's wrapper finalises the
     * embedded Python there, which aborts once numpy.random has been imported (see
     * docs/controller-design.md). */
    _exit(0);
}
