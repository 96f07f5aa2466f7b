/* Loading a shared library, one source for Linux (dlopen) and Windows (LoadLibrary): the hosts of
 * tests/native_host/ include it, so that the same host runs an FMU's linux64 .so and, cross-compiled with
 * mingw-w64 and run under wine64, its win64 .dll. */
#ifndef NATIVE_HOST_LIBRARY_H
#define NATIVE_HOST_LIBRARY_H

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library;
static inline library open_library(const char *path) { return LoadLibraryA(path); }
static inline void *symbol(library l, const char *name) { return (void *)(size_t)GetProcAddress(l, name); }
static inline void close_library(library l) { FreeLibrary(l); }
static inline const char *library_error(void) { return "LoadLibrary failed (see GetLastError)"; }
#else
#include <dlfcn.h>
typedef void *library;
static inline library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static inline void *symbol(library l, const char *name) { return dlsym(l, name); }
static inline void close_library(library l) { dlclose(l); }
static inline const char *library_error(void) { return dlerror(); }
#endif

#endif
