#include "core/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace amrstitch {

int resolve_threads(int threads) {
    if (threads > 0) return threads;
    const unsigned hw = std::thread::hardware_concurrency();
    return hw == 0 ? 1 : static_cast<int>(hw);
}

void parallel_for(size_t n, int threads, const std::function<void(size_t, int)>& fn,
                  const std::function<bool()>& stop) {
    const int workers =
        static_cast<int>(std::min<size_t>(static_cast<size_t>(resolve_threads(threads)), n));
    if (workers <= 0) return;
    std::atomic<size_t> next{0};
    std::atomic<bool> failed{false};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto work = [&](int worker) {
        for (;;) {
            if (failed.load(std::memory_order_relaxed)) return;
            if (stop && stop()) return;
            const size_t item = next.fetch_add(1, std::memory_order_relaxed);
            if (item >= n) return;
            try {
                fn(item, worker);
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (!error) error = std::current_exception();
                failed = true;
                return;
            }
        }
    };
    if (workers == 1) {
        work(0);
    } else {
        std::vector<std::thread> pool;
        pool.reserve(static_cast<size_t>(workers - 1));
        for (int w = 1; w < workers; ++w) {
            // A thread that cannot start (address-space or process limits) is not an
            // error: the items go to the threads that did start, the caller's included.
            try {
                pool.emplace_back(work, w);
            } catch (const std::system_error&) {
                break;
            }
        }
        work(0);
        for (auto& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
}

}  // namespace amrstitch
