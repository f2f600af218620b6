// What a persistent thread pool would save: the cost of one parallel_for (thread_pool.h),
// which starts its workers on every call. A pass makes two calls (planning and tiles).
//
//     g++ -O2 -std=c++17 -Inative/src bench/thread_start.cpp native/src/core/thread_pool.cpp \
//         -lpthread -o /tmp/thread_start && /tmp/thread_start
//
// Prints one line per thread count: microseconds per call with an empty body.
#include <chrono>
#include <cstdio>

#include "core/thread_pool.h"

int main() {
    constexpr int kCalls = 2000;
    for (const int threads : {1, 2, 4}) {
        const auto start = std::chrono::steady_clock::now();
        for (int i = 0; i < kCalls; ++i) amrstitch::parallel_for(4, threads, [](size_t, int) {});
        const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
        std::printf("threads %d: %.1f us per parallel_for\n", threads, 1e6 * took.count() / kCalls);
    }
    return 0;
}
