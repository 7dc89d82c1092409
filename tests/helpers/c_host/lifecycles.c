/* Many whole life cycles of one FMU in one process, counting what it allocates in its steps and how the
 * process grows: the memory checks of the native FMUs (tests/test_native_c.py).
 *
 *   lifecycles --runs N [--warm-up W] FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP [VR=VALUE | VR~VALUE ...] -- VR ...
 *
 * The binary is loaded once. Each of the W + N runs (W: default 0) instantiates, sets the start values (VR=VALUE: a Real set
 * before fmi2SetupExperiment; VR~VALUE: an input, set so and again before every step), initializes, takes
 * STEPS steps of fmi2DoStep reading the Real outputs named after "--" at every communication point,
 * terminates and frees the instance. Built with -DCOUNT_ALLOCATIONS the host defines malloc, calloc,
 * realloc and free itself (the FMU's calls reach them: the executable comes first in the symbol lookup)
 * and counts the calls made from the first set of a step's inputs to the last read of the last step.
 * Prints on stdout "allocations in steps: K" (with COUNT_ALLOCATIONS), "resident after run R: B bytes"
 * after the W warm-up runs and after the last, and the outputs of the last run's last point as
 * "outputs: v1,v2,..." (%.17g). Exit code 0 on success, 1 with a message on failure.
 */
#include <string.h>
#include <unistd.h>

#include "fmi_host.h"

#define MAX_VALUES 256

#ifdef COUNT_ALLOCATIONS
/* glibc's own allocator under the names the host takes over */
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);

static int counting;
static long allocations;

void *malloc(size_t size)
{
    allocations += counting;
    return __libc_malloc(size);
}

void *calloc(size_t count, size_t size)
{
    allocations += counting;
    return __libc_calloc(count, size);
}

void *realloc(void *pointer, size_t size)
{
    allocations += counting;
    return __libc_realloc(pointer, size);
}

void free(void *pointer)
{
    allocations += counting && pointer;
    __libc_free(pointer);
}
#endif

/* the process's resident memory (bytes), from /proc/self/statm */
static long resident(void)
{
    long pages = 0, size = 0;
    FILE *statm = fopen("/proc/self/statm", "r");
    if (!statm || fscanf(statm, "%ld %ld", &size, &pages) != 2) {
        fprintf(stderr, "cannot read /proc/self/statm\n");
        exit(1);
    }
    fclose(statm);
    return pages * sysconf(_SC_PAGESIZE);
}

int main(int argc, char **argv)
{
    int a = 3;
    long warm_up = 0;
    if (argc > 4 && strcmp(argv[3], "--warm-up") == 0)
        warm_up = atol(argv[4]), a = 5;
    if (argc < a + 5 || strcmp(argv[1], "--runs") != 0 || warm_up < 0) {
        fprintf(stderr, "usage: lifecycles --runs N [--warm-up W] FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP "
                        "[VR=VALUE | VR~VALUE ...] -- VR ...\n");
        return 1;
    }
    long runs = warm_up + atol(argv[2]), steps = atol(argv[a + 3]);
    const char *dir = argv[a], *model = argv[a + 1], *guid = argv[a + 2];
    double h = atof(argv[a + 4]);
    fmi2ValueReference set_vr[MAX_VALUES], input_vr[MAX_VALUES], get_vr[MAX_VALUES];
    fmi2Real set_value[MAX_VALUES], input_value[MAX_VALUES], value[MAX_VALUES];
    size_t n_set = 0, n_inputs = 0, n_get = 0;
    for (a += 5; a < argc && strcmp(argv[a], "--") != 0; a++) {
        char *mark = strpbrk(argv[a], "=~");
        if (!mark || n_set == MAX_VALUES || n_inputs == MAX_VALUES) {
            fprintf(stderr, "expected VR=VALUE or VR~VALUE, got %s\n", argv[a]);
            return 1;
        }
        if (*mark == '~')
            input_vr[n_inputs] = (fmi2ValueReference)atol(argv[a]), input_value[n_inputs++] = atof(mark + 1);
        else
            set_vr[n_set] = (fmi2ValueReference)atol(argv[a]), set_value[n_set++] = atof(mark + 1);
    }
    for (a++; a < argc && n_get < MAX_VALUES; a++)
        get_vr[n_get++] = (fmi2ValueReference)atol(argv[a]);

    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    Fmi2 f;
    void *library = load_fmi2(path, model, &f);
    if (!library)
        return 1;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    for (long run = 1; run <= runs; run++) {
        fmi2Component c = f.instantiate("lifecycles", 1 /* fmi2CoSimulation */, guid, resources, &callbacks, 0, 0);
        if (!c) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 1;
        }
        if (n_set)
            check(f.set_real(c, set_vr, n_set, set_value), "fmi2SetReal (start values)");
        if (n_inputs)
            check(f.set_real(c, input_vr, n_inputs, input_value), "fmi2SetReal (inputs)");
        check(f.setup(c, 0, 0.0, 0.0, 1, steps * h), "fmi2SetupExperiment");
        check(f.enter(c), "fmi2EnterInitializationMode");
        check(f.exit_init(c), "fmi2ExitInitializationMode");
        check(f.get_real(c, get_vr, n_get, value), "fmi2GetReal");
#ifdef COUNT_ALLOCATIONS
        counting = 1;
#endif
        for (long i = 0; i < steps; i++) {
            if (n_inputs)
                check(f.set_real(c, input_vr, n_inputs, input_value), "fmi2SetReal (inputs)");
            check(f.do_step(c, i * h, h, 1), "fmi2DoStep");
            check(f.get_real(c, get_vr, n_get, value), "fmi2GetReal");
        }
#ifdef COUNT_ALLOCATIONS
        counting = 0;
#endif
        check(f.terminate(c), "fmi2Terminate");
        f.free_instance(c);
        if (run == warm_up || run == runs)
            printf("resident after run %ld: %ld bytes\n", run, resident());
    }
#ifdef COUNT_ALLOCATIONS
    printf("allocations in steps: %ld\n", allocations);
#endif
    printf("outputs: ");
    for (size_t j = 0; j < n_get; j++)
        printf(j ? ",%.17g" : "%.17g", value[j]);
    putchar('\n');
    dlclose(library);
    return 0;
}
