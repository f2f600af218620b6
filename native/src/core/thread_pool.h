// A minimal parallel_for over independent work items (image tiles) on std::thread.
#pragma once

#include <cstddef>
#include <functional>

namespace amrstitch {

// 0 -> std::thread::hardware_concurrency() (at least 1); at most kMaxThreads.
constexpr int kMaxThreads = 1024;
int resolve_threads(int threads);

// Runs fn(item, worker) for every item in [0, n) on up to `threads` threads. Items are
// handed out through an atomic counter, so uneven tiles balance themselves. `stop` (if
// set) is polled before each item; once it returns true no new item starts. The first
// exception thrown by fn is rethrown on the calling thread after all workers joined.
// Threads that fail to start are skipped (the work runs on fewer threads, at least the
// calling one), so a thread limit never aborts the process.
void parallel_for(size_t n, int threads, const std::function<void(size_t, int)>& fn,
                  const std::function<bool()>& stop = {});

}  // namespace amrstitch
