/* The binary of every sharpfmu FMU on Linux: a loader in front of pythonfmu's binary.

   pythonfmu 0.7.0's linux64 binary (shipped beside this one as pythonfmu-export.so) runs the
   FMU's Python class, but it only works inside a process that already has a Python
   interpreter: it does not link libpython, takes the resource URI with only %20 decoded,
   forwards log messages only when the host turned debug logging on, and ignores the GUID.
   This loader is what the host loads; on fmi2Instantiate it
     1. decodes the resource URI (file:///, file:/, file://localhost/, %XX escapes),
     2. checks the GUID against the one of the FMU's model description (guid= in
        sharpfmu-loader.txt),
     3. makes a Python interpreter available: none is needed in a Python host; in a C/C++
        host it loads the libpython recorded at build time (sharpfmu-loader.txt beside this
        file: libpython=, home=, init= lines) with RTLD_GLOBAL and starts it once, without signal
        handlers and never finalised (Py_FinalizeEx with numba's and BLAS's threads alive is
        not safe; the operating system reclaims the process),
     4. loads pythonfmu-export.so, to which calls.c forwards every other fmi2 call (returning
        the status the model logged, fmi2Fatal latched), with a logger that always relays
        warnings and errors and the rest only when debug logging is on, and orders its exit
        handlers so that they do not write into freed memory (load_impl).
   Built by sharpfmu.common.fmi.loader with the C compiler; no Python headers are needed. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <wchar.h>

#include "loader.h"

#define IMPL_FILE "pythonfmu-export.so"
#define CONFIG_FILE "sharpfmu-loader.txt"

Impl impl;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static char loader_dir[4096];

void say(const fmi2CallbackFunctions *host, const char *name, fmi2Status status, const char *category,
                const char *message) {
    if (host == NULL || host->logger == NULL) return;
    size_t n = strlen(message);
    char *text = malloc(2 * n + 1), *out = text;
    if (text == NULL) return;
    for (const char *p = message; *p; ++p) {
        if (*p == '%') *out++ = '%';
        *out++ = *p;
    }
    *out = '\0';
    host->logger(host->componentEnvironment, name, status, category, text);
    free(text);
}

void sayf(const fmi2CallbackFunctions *host, const char *name, fmi2Status status, const char *fmt, ...) {
    char message[8192];
    va_list args;
    va_start(args, fmt);
    vsnprintf(message, sizeof message, fmt, args);
    va_end(args);
    say(host, name, status, status >= fmi2Error ? "logStatusError" : "logStatusWarning", message);
}

/* The directory of this loader (binaries/linux64 of the unpacked FMU). */
static int find_loader_dir(void) {
    Dl_info info;
    if (loader_dir[0]) return 0;
    if (!dladdr((void *)&find_loader_dir, &info) || info.dli_fname == NULL) return -1;
    snprintf(loader_dir, sizeof loader_dir, "%s", info.dli_fname);
    char *slash = strrchr(loader_dir, '/');
    if (slash == NULL) return -1;
    *slash = '\0';
    return 0;
}

static int hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* A file URI (RFC 8089: file:///p, file:/p, file://localhost/p) or a plain path -> path. */
static int path_from_uri(const char *uri, char *path, size_t size) {
    const char *p = uri;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (*p != '/') return -1;  /* a remote host */
        }
    }
    size_t n = 0;
    for (; *p; ++p) {
        char c = *p;
        if (c == '%' && hex(p[1]) >= 0 && hex(p[2]) >= 0) {
            c = (char)(16 * hex(p[1]) + hex(p[2]));
            p += 2;
        }
        if (n + 1 >= size) return -1;
        path[n++] = c;
    }
    while (n > 1 && path[n - 1] == '/') --n;
    path[n] = '\0';
    return 0;
}

/* The value of `key=` in sharpfmu-loader.txt beside the loader ("" if absent). */
static void config(const char *key, char *value, size_t size) {
    char path[4200], line[4200];
    value[0] = '\0';
    snprintf(path, sizeof path, "%s/" CONFIG_FILE, loader_dir);
    FILE *f = fopen(path, "r");
    if (f == NULL) return;
    size_t k = strlen(key);
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (strncmp(line, key, k) == 0 && line[k] == '=') {
            snprintf(value, size, "%s", line + k + 1);
            break;
        }
    }
    fclose(f);
}

/* Run every `init=` line of sharpfmu-loader.txt in the Python just started (GIL held):
   the build environment's site directories. Returns 0, or -1 if a line failed. */
static int run_init_lines(void) {
    typedef int run_t(const char *);
    run_t *run = (run_t *)dlsym(RTLD_DEFAULT, "PyRun_SimpleString");
    char path[4200], line[4200];
    snprintf(path, sizeof path, "%s/" CONFIG_FILE, loader_dir);
    FILE *f = fopen(path, "r");
    if (f == NULL || run == NULL) {
        if (f) fclose(f);
        return run == NULL ? -1 : 0;
    }
    int status = 0;
    while (status == 0 && fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (strncmp(line, "init=", 5) == 0) status = run(line + 5);
    }
    fclose(f);
    return status;
}

/* Every FMU has its own copy of this loader (and of `lock`), and hosts such as ecos instantiate
   FMUs from several threads at once: the start of Python is serialised across the copies by an
   flock on the loader configuration's libpython (flock locks conflict between open files of
   one process too). Returns the locked descriptor, or -1 (nothing to lock: a Python host). */
static int lock_python_start(void) {
    char libpython[4096];
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) return -1;
    config("libpython", libpython, sizeof libpython);
    int fd = libpython[0] ? open(libpython, O_RDONLY | O_CLOEXEC) : -1;
    if (fd >= 0 && flock(fd, LOCK_EX) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* A running Python interpreter whose API symbols are global: the host's, else the recorded
   libpython started here. Returns an error message or NULL. */
static const char *ensure_python(char *detail, size_t size) {
    typedef int is_initialized_t(void);
    is_initialized_t *is_initialized = (is_initialized_t *)dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (is_initialized == NULL) {
        char libpython[4096];
        config("libpython", libpython, sizeof libpython);
        void *lib = libpython[0] ? dlopen(libpython, RTLD_NOW | RTLD_GLOBAL) : NULL;
        if (lib == NULL) {
            snprintf(detail, size, "cannot load libpython '%s' recorded in %s/%s (%s); this FMU was built with "
                     "that Python: install it there, or load the FMU from a Python process", libpython,
                     loader_dir, CONFIG_FILE, libpython[0] ? dlerror() : "no libpython= line");
            return detail;
        }
        is_initialized = (is_initialized_t *)dlsym(lib, "Py_IsInitialized");
        if (is_initialized == NULL) return "libpython has no Py_IsInitialized";
    }
    if (is_initialized()) return NULL;
    typedef void set_home_t(const wchar_t *);
    typedef void initialize_t(int);
    typedef void *save_thread_t(void);
    set_home_t *set_home = (set_home_t *)dlsym(RTLD_DEFAULT, "Py_SetPythonHome");
    initialize_t *initialize = (initialize_t *)dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    save_thread_t *save_thread = (save_thread_t *)dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    if (initialize == NULL || save_thread == NULL) return "libpython lacks Py_InitializeEx or PyEval_SaveThread";
    static wchar_t home[4096];
    char home_utf8[4096];
    config("home", home_utf8, sizeof home_utf8);
    if (set_home && home_utf8[0] && getenv("PYTHONHOME") == NULL &&
        mbstowcs(home, home_utf8, sizeof home / sizeof home[0]) != (size_t)-1)
        set_home(home);
    initialize(0);       /* 0: the host keeps its signal handlers (SIGINT) */
    if (run_init_lines() != 0) {
        save_thread();
        snprintf(detail, size, "an init= line of %s/%s failed (its Python traceback is on stderr)", loader_dir,
                 CONFIG_FILE);
        return detail;
    }
    save_thread();       /* release the GIL: pythonfmu takes it per call, from any thread */
    return NULL;
}

static const char *load_impl(char *detail, size_t size) {
    if (impl.Instantiate) return NULL;
    char path[4200];
    snprintf(path, sizeof path, "%s/" IMPL_FILE, loader_dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        snprintf(detail, size, "cannot load %s: %s", path, dlerror());
        return detail;
    }
    /* The binary keeps its Python-state object in a global std::shared_ptr. Its C++ destructor,
       registered with atexit when the binary is loaded, frees the object at exit; the binary's
       ELF destructor (finalizePythonInterpreter), run after every atexit handler, then resets
       that destroyed pointer: a decrement inside the freed block, which corrupts the heap's free
       lists when the block heads a bin ("corrupted double-linked list" later in the exit).
       Registered now, after the binary's destructor, finalizePythonInterpreter runs before it
       (atexit runs the last registered first; at dlclose of this loader when the host unloads
       it first) and resets the live pointer: both later steps find it empty. */
    void (*reset_python_state)(void) = (void (*)(void))dlsym(lib, "finalizePythonInterpreter");
    if (reset_python_state) atexit(reset_python_state);
#define RESOLVE(name) \
    if ((impl.name = (fmi2##name##TYPE *)dlsym(lib, "fmi2" #name)) == NULL) { \
        snprintf(detail, size, "%s has no fmi2" #name, path); \
        return detail; \
    }
    CALLS(RESOLVE)
#undef RESOLVE
    return NULL;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resource_uri,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging) {
    char resources[4096], expected[256], detail[8192];
    const char *error = NULL;
    if (name == NULL) name = "";
    if (type != fmi2CoSimulation) {
        sayf(functions, name, fmi2Error, "fmi2Instantiate: this FMU supports co-simulation only");
        return NULL;
    }
    if (resource_uri == NULL || path_from_uri(resource_uri, resources, sizeof resources) != 0) {
        sayf(functions, name, fmi2Error, "fmi2Instantiate: resource location '%s' is not a local file URI",
             resource_uri ? resource_uri : "(null)");
        return NULL;
    }
    struct stat st;
    char entry[4200];
    snprintf(entry, sizeof entry, "%s/slavemodule.txt", resources);
    if (stat(entry, &st) != 0) {
        sayf(functions, name, fmi2Error, "fmi2Instantiate: %s not found (resource location '%s'): %s", entry,
             resource_uri, strerror(errno));
        return NULL;
    }
    pthread_mutex_lock(&lock);
    int process_lock = -1;
    if (find_loader_dir() != 0) error = "cannot locate the loader's own file (dladdr)";
    if (error == NULL) process_lock = lock_python_start();
    if (error == NULL) {
        config("guid", expected, sizeof expected);
        if (guid == NULL || strcmp(guid, expected) != 0) {
            snprintf(detail, sizeof detail, "GUID '%s' is not this FMU's '%s' (its modelDescription.xml): "
                     "the host read the model description of another FMU", guid ? guid : "(null)", expected);
            error = detail;
        }
    }
    if (error == NULL) error = ensure_python(detail, sizeof detail);
    if (error == NULL) error = load_impl(detail, sizeof detail);
    if (process_lock >= 0) close(process_lock);  /* releases the flock */
    pthread_mutex_unlock(&lock);
    if (error) {
        sayf(functions, name, fmi2Error, "fmi2Instantiate: %s", error);
        return NULL;
    }
    Instance *in = calloc(1, sizeof *in);
    if (in == NULL) return NULL;
    in->host = *functions;
    in->relay = *functions;
    in->relay.logger = relay_log;
    in->relay.componentEnvironment = in;
    in->logging = logging;
    snprintf(in->name, sizeof in->name, "%s", name);
    /* pythonfmu always logs; relay_log applies the host's switch */
    in->component = impl.Instantiate(name, type, guid, resources, &in->relay, visible, fmi2True);
    if (in->component == NULL) {
        free(in);
        return NULL;
    }
    return in;
}
