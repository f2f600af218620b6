// Run a piece of lazy initialisation once, for many threads. Unlike std::call_once, an
// exception thrown by the initialiser just propagates (the next caller tries again):
// std::call_once with an exception leaves waiting threads blocked on some runtimes
// (ThreadSanitizer's interceptors, older libstdc++), issue 12.
#pragma once

#include <atomic>
#include <mutex>

namespace amrstitch {

class Once {
  public:
    template <typename Fn>
    void run(Fn&& fn) {
        if (done_.load(std::memory_order_acquire)) return;
        std::lock_guard<std::mutex> lock(mutex_);
        if (done_.load(std::memory_order_relaxed)) return;
        fn();
        done_.store(true, std::memory_order_release);
    }

  private:
    std::mutex mutex_;
    std::atomic<bool> done_{false};
};

}  // namespace amrstitch
