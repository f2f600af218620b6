// Debug-build assertions at invariants of the numeric kernels. AMRSTITCH_DCHECK(cond)
// aborts with the file, line and condition when cond is false, but only where the build
// defines AMRSTITCH_ENABLE_DCHECK (the C++ tests and the sanitizer builds do); elsewhere it
// compiles to nothing and cond is never evaluated, so release wheels pay nothing.
#pragma once

#ifdef AMRSTITCH_ENABLE_DCHECK
#include <cstdio>
#include <cstdlib>

namespace amrstitch::detail {
[[noreturn]] inline void dcheck_failed(const char* cond, const char* file, int line) {
    std::fprintf(stderr, "%s:%d: DCHECK failed: %s\n", file, line, cond);
    std::abort();
}
}  // namespace amrstitch::detail

#define AMRSTITCH_DCHECK(cond) \
    ((cond) ? static_cast<void>(0) : ::amrstitch::detail::dcheck_failed(#cond, __FILE__, __LINE__))
#else
// sizeof keeps the condition's variables "used" without evaluating anything.
#define AMRSTITCH_DCHECK(cond) static_cast<void>(sizeof((cond) ? 1 : 0))
#endif
