/* What the C hosts of the tests share (host.c, lifecycles.c): the FMI 2.0 types and functions they call,
 * declared here so that they build with a C compiler alone, a logger that prints every message on stderr,
 * the lookup and status checks that end the host with a message, and the loading of a binary: dlopen
 * where there is one, LoadLibrary on Windows (host.c cross-compiled with mingw-w64, run under wine). */
#ifndef CDPR_TEST_FMI_HOST_H
#define CDPR_TEST_FMI_HOST_H

#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status; /* fmi2OK = 0 */

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*Call)(fmi2Component);
typedef fmi2Status (*GetReals)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetReals)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*SetBooleans)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Boolean *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

static inline void logger(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list args;
    (void)env, (void)status;
    va_start(args, message);
    fprintf(stderr, "[%s] %s: ", instance, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

/* The platform's binary of an FMU (FMI 2.0: binaries/<platform>/<model><suffix>) and its loader. A library
 * is an opaque handle; library_error() says why the last call failed. */
#ifdef _WIN32
#define PLATFORM "win64"
#define BINARY_SUFFIX ".dll"

static inline void *library_open(const char *path, int global)
{
    (void)global;   /* Windows resolves a DLL's imports by the DLL's own import table: there is no global namespace */
    return (void *)LoadLibraryA(path);
}

static inline void *library_symbol(void *library, const char *name)
{
    return (void *)GetProcAddress((HMODULE)library, name);   /* as dlsym gives it: the caller casts it back */
}

static inline int library_close(void *library)
{
    return FreeLibrary((HMODULE)library) ? 0 : -1;
}

/* whether the binary at path is still loaded in the process (without loading it or counting a reference) */
static inline int library_loaded(const char *path)
{
    return GetModuleHandleA(path) != NULL;
}

static inline const char *library_error(void)
{
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#define PLATFORM "linux64"
#define BINARY_SUFFIX ".so"

static inline void *library_open(const char *path, int global)
{
    return dlopen(path, RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
}

static inline void *library_symbol(void *library, const char *name)
{
    return dlsym(library, name);
}

static inline int library_close(void *library)
{
    return dlclose(library);
}

static inline int library_loaded(const char *path)
{
    void *again = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
    if (again)
        dlclose(again);
    return again != NULL;
}

static inline const char *library_error(void)
{
    return dlerror();
}
#endif

static inline void *symbol(void *library, const char *model, const char *name)
{
    void *f = library_symbol(library, name);
    if (!f) {
        fprintf(stderr, "%s: no symbol %s\n", model, name);
        exit(1);
    }
    return f;
}

static inline void check(fmi2Status status, const char *call)
{
    if (status != 0) {
        fprintf(stderr, "%s returned status %d\n", call, status);
        exit(1);
    }
}

/* The FMI functions the hosts call, from one loaded binary. */
typedef struct {
    Instantiate instantiate;
    SetupExperiment setup;
    Call enter, exit_init, terminate;
    SetReals set_real;
    SetBooleans set_boolean;
    GetReals get_real;
    DoStep do_step;
    FreeInstance free_instance;
} Fmi2;

/* load the binary at `path` (dlopen: RTLD_LOCAL) and look up its functions into `f`; NULL after a message */
static inline void *load_fmi2(const char *path, const char *model, Fmi2 *f)
{
    void *library = library_open(path, 0);
    if (!library) {
        fprintf(stderr, "cannot load the FMU: %s\n", library_error());
        return NULL;
    }
    f->instantiate = (Instantiate)symbol(library, model, "fmi2Instantiate");
    f->setup = (SetupExperiment)symbol(library, model, "fmi2SetupExperiment");
    f->enter = (Call)symbol(library, model, "fmi2EnterInitializationMode");
    f->exit_init = (Call)symbol(library, model, "fmi2ExitInitializationMode");
    f->terminate = (Call)symbol(library, model, "fmi2Terminate");
    f->set_real = (SetReals)symbol(library, model, "fmi2SetReal");
    f->set_boolean = (SetBooleans)symbol(library, model, "fmi2SetBoolean");
    f->get_real = (GetReals)symbol(library, model, "fmi2GetReal");
    f->do_step = (DoStep)symbol(library, model, "fmi2DoStep");
    f->free_instance = (FreeInstance)symbol(library, model, "fmi2FreeInstance");
    return library;
}

#endif
