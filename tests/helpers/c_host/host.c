/* A minimal FMI 2.0 co-simulation host in C: what a non-Python tool does with one of our FMUs.
 *
 *   host [--libpython PATH] [--cycles N] [--quiet] FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP [VR=VALUE ...] -- VR ...
 *
 * FMU_DIR is the unpacked FMU; the binary run is binaries/linux64/MODEL.so, or built for Windows (mingw-w64,
 * with -D__USE_MINGW_ANSI_STDIO=1 for C99's %.17g) binaries/win64/MODEL.dll, loaded with LoadLibrary and
 * unloaded with FreeLibrary where the text below says dlopen and dlclose. With --libpython the Python
 * runtime is loaded first with RTLD_GLOBAL: pythonfmu's binary is not linked against libpython and takes
 * its Py* symbols from the global namespace, so without it dlopen fails on the first undefined Py* symbol.
 * VR=VALUE pairs are start values (parameters, and inputs then held), set before
 * fmi2SetupExperiment, Real ones but for VALUE true or false (or True, False: a Boolean); the VRs after "--" name the
 * Real outputs to print. --quiet instantiates with loggingOn false (fmpy's container FMU logs every FMI call
 * it makes to its components otherwise).
 * Each of the N cycles (default 1) is the whole life cycle: dlopen the binary, fmi2Instantiate,
 * set up, initialize, STEPS steps of fmi2DoStep, fmi2Terminate, fmi2FreeInstance, dlclose. A cycle
 * prints "cycle,time,out1,out2,..." at every communication point (%.17g), and after its dlclose
 * "cycle K: unloaded" or "cycle K: still loaded" on stderr. The process then returns from main, so
 * the C runtime's exit handlers run. Exit code 0 on success, 1 with a message on failure.
 */
#include "fmi_host.h"

typedef struct {
    const char *dir, *model, *guid;
    int logging;
    long steps;
    double h;
    const fmi2ValueReference *set_vr, *get_vr, *flag_vr;
    const fmi2Real *set_value;
    const fmi2Boolean *flag_value;
    size_t n_set, n_get, n_flags;
} Run;

/* One life cycle of the FMU, from dlopen to dlclose; returns 0, or 1 after a message. */
static int cycle(const Run *run, int k)
{
    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s" BINARY_SUFFIX, run->dir, run->model);
    snprintf(resources, sizeof resources, "file://%s/resources", run->dir);
    const char *model = run->model;
    Fmi2 f;
    void *library = load_fmi2(path, model, &f);
    if (!library)
        return 1;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = f.instantiate("host", 1 /* fmi2CoSimulation */, run->guid, resources, &callbacks, 0, run->logging);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    fmi2Real value[256];
    if (run->n_set)
        check(f.set_real(c, run->set_vr, run->n_set, run->set_value), "fmi2SetReal (start values)");
    if (run->n_flags)
        check(f.set_boolean(c, run->flag_vr, run->n_flags, run->flag_value), "fmi2SetBoolean (start values)");
    check(f.setup(c, 0, 0.0, 0.0, 1, run->steps * run->h), "fmi2SetupExperiment");
    check(f.enter(c), "fmi2EnterInitializationMode");
    check(f.exit_init(c), "fmi2ExitInitializationMode");
    for (long i = 0;; i++) {
        double t = i * run->h;
        check(f.get_real(c, run->get_vr, run->n_get, value), "fmi2GetReal");
        printf("%d,%.17g", k, t);
        for (size_t j = 0; j < run->n_get; j++)
            printf(",%.17g", value[j]);
        putchar('\n');
        if (i == run->steps)
            break;
        check(f.do_step(c, t, run->h, 1), "fmi2DoStep");
    }
    check(f.terminate(c), "fmi2Terminate");
    f.free_instance(c);
    fflush(stdout);
    if (library_close(library) != 0) {
        fprintf(stderr, "unloading failed: %s\n", library_error());
        return 1;
    }
    fprintf(stderr, "cycle %d: %s\n", k, library_loaded(path) ? "still loaded" : "unloaded");
    return 0;
}

int main(int argc, char **argv)
{
    int a = 1, cycles = 1, logging = 1;
    if (a + 1 < argc && strcmp(argv[a], "--libpython") == 0) {
        if (!library_open(argv[a + 1], 1)) {
            fprintf(stderr, "cannot load the Python runtime: %s\n", library_error());
            return 1;
        }
        a += 2;
    }
    if (a + 1 < argc && strcmp(argv[a], "--cycles") == 0) {
        cycles = atoi(argv[a + 1]);
        a += 2;
    }
    if (a < argc && strcmp(argv[a], "--quiet") == 0) {
        logging = 0;
        a++;
    }
    if (argc - a < 5 || cycles < 1) {
        fprintf(stderr, "usage: host [--libpython PATH] [--cycles N] [--quiet] FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP "
                        "[VR=VALUE ...] -- VR ...\n");
        return 1;
    }
    Run run = {argv[a], argv[a + 1], argv[a + 2], logging, atol(argv[a + 3]), atof(argv[a + 4]), NULL, NULL, NULL, NULL, NULL,
               0, 0, 0};
    a += 5;

    fmi2ValueReference set_vr[256], get_vr[256], flag_vr[256];
    fmi2Real set_value[256];
    fmi2Boolean flag_value[256];
    size_t n_set = 0, n_get = 0, n_flags = 0;
    for (; a < argc && strcmp(argv[a], "--") != 0 && n_set < 256 && n_flags < 256; a++) {
        char *eq = strchr(argv[a], '=');
        if (!eq) {
            fprintf(stderr, "expected VR=VALUE, got %s\n", argv[a]);
            return 1;
        }
        int truth = strcmp(eq + 1, "true") == 0 || strcmp(eq + 1, "True") == 0;   /* Python's repr, too */
        if (truth || strcmp(eq + 1, "false") == 0 || strcmp(eq + 1, "False") == 0) {
            flag_vr[n_flags] = (fmi2ValueReference)atol(argv[a]);
            flag_value[n_flags++] = truth;
            continue;
        }
        set_vr[n_set] = (fmi2ValueReference)atol(argv[a]);
        set_value[n_set++] = atof(eq + 1);
    }
    for (a++; a < argc && n_get < 256; a++)
        get_vr[n_get++] = (fmi2ValueReference)atol(argv[a]);
    run.set_vr = set_vr, run.set_value = set_value, run.n_set = n_set;
    run.flag_vr = flag_vr, run.flag_value = flag_value, run.n_flags = n_flags;
    run.get_vr = get_vr, run.n_get = n_get;

    for (int k = 1; k <= cycles; k++)
        if (cycle(&run, k) != 0)
            return 1;
    return 0;
}
