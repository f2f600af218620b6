/* pyconfig.h for cross-compiling a CPython 3.11+ extension module for 64-bit Windows
 * with Clang/MinGW (Zig's x86_64-windows-gnu) on another OS. .ci/cross_python.py puts it
 * in place of the host's pyconfig.h in a copy of the Python headers.
 *
 * Only what the public headers read to lay out their types and declare their imports:
 * LLP64 sizes (long is 32 bits, wchar_t 16), the C API imported from pythonXY.dll, and
 * Windows threads. Python.h takes the rest from the compiler's own headers. */
#ifndef Py_CONFIG_H
#define Py_CONFIG_H

#if !defined(_WIN64) || !defined(__x86_64__)
#error "this pyconfig.h describes win_amd64 only"
#endif

#include <io.h>
#include <stdio.h>
#include <basetsd.h>

#define MS_WIN32
#define MS_WIN64
#define MS_WINDOWS
#define NT_THREADS
#define WITH_THREAD
#define Py_ENABLE_SHARED 1 /* the interpreter is python3XY.dll */
#define HAVE_DECLSPEC_DLL  /* PyAPI_FUNC / PyAPI_DATA are __declspec(dllimport) */
#define PLATFORM "win32"
#define COMPILER "[clang]"
#define PYD_PLATFORM_TAG "win_amd64"
#define Py_WINVER 0x0A00
#define Py_NTDDI NTDDI_WIN10

typedef long long Py_ssize_t;
#define PY_SSIZE_T_MAX LLONG_MAX
#define HAVE_PY_SSIZE_T 1
/* pid_t comes from MinGW's <sys/types.h> (64 bits there). */

#define SIZEOF_SHORT 2
#define SIZEOF_INT 4
#define SIZEOF_LONG 4
#define ALIGNOF_LONG 4
#define SIZEOF_LONG_LONG 8
#define SIZEOF_DOUBLE 8
#define SIZEOF_FLOAT 4
#define SIZEOF_VOID_P 8
#define SIZEOF_SIZE_T 8
#define ALIGNOF_SIZE_T 8
#define ALIGNOF_MAX_ALIGN_T 8
#define SIZEOF_TIME_T 8
#define SIZEOF_OFF_T 4
#define SIZEOF_FPOS_T 8
#define SIZEOF_HKEY 8
#define SIZEOF_WCHAR_T 2
#define SIZEOF__BOOL 1
#define SIZEOF_PID_T 8
#define LONG_BIT 32
#define WORD_BIT 32
#define HAVE_LARGEFILE_SUPPORT
#define HAVE_UINTPTR_T 1
#define HAVE_INTPTR_T 1
#define PY_LONG_LONG long long
#define PY_LLONG_MIN LLONG_MIN
#define PY_LLONG_MAX LLONG_MAX
#define PY_ULLONG_MAX ULLONG_MAX
#define PY_UINT32_T uint32_t
#define PY_UINT64_T uint64_t
#define PY_INT32_T int32_t
#define PY_INT64_T int64_t
#define DOUBLE_IS_LITTLE_ENDIAN_IEEE754 1

#define HAVE_STDDEF_H 1
#define HAVE_WCHAR_H 1
#define HAVE_ERRNO_H 1
#define HAVE_FCNTL_H 1
#define HAVE_SIGNAL_H 1
#define HAVE_SYS_STAT_H 1
#define HAVE_SYS_TYPES_H 1
#define HAVE_PROCESS_H 1
#define HAVE_DIRECT_H 1
#define HAVE_IO_H
#define HAVE_STRFTIME
#define HAVE_DYNAMIC_LOADING
#define WITH_DOC_STRINGS 1
#define WITH_PYMALLOC 1
#define STDC_HEADERS 1

#endif /* !Py_CONFIG_H */
