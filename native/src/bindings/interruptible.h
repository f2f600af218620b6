// Long native work that Ctrl-C can stop (issue 12). The work runs on a helper thread
// without the GIL; the calling thread wakes every `poll` to take the GIL and run
// PyErr_CheckSignals (Python handles signals only there). When a handler raises
// (KeyboardInterrupt from SIGINT), `cancel` is set so the work stops at its next check,
// and once it has returned the Python exception is raised.
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <future>
#include <optional>
#include <system_error>
#include <thread>
#include <utility>

namespace amrstitch::bindings {

template <typename Fn>
auto run_interruptible(std::atomic<bool>& cancel, Fn&& fn,
                       std::chrono::milliseconds poll = std::chrono::milliseconds(50))
    -> decltype(fn()) {
    namespace py = pybind11;
    using Result = decltype(fn());
    std::packaged_task<Result()> task(std::forward<Fn>(fn));
    std::future<Result> done = task.get_future();
    std::optional<py::error_already_set> error;  // set when a signal handler raises
    {
        py::gil_scoped_release release;
        std::thread worker;
        try {
            // By reference: if the thread cannot start, the task is still here to run.
            worker = std::thread([&task] { task(); });
        } catch (const std::system_error&) {
            // No thread to spare: run here, without signal polling.
            task();
            return done.get();
        }
        while (done.wait_for(poll) != std::future_status::ready) {
            if (error) continue;  // cancelled: just wait for the work to stop
            py::gil_scoped_acquire gil;
            if (PyErr_CheckSignals() != 0) {
                error.emplace();  // takes the pending exception
                cancel = true;
            }
        }
        worker.join();
    }
    if (error) throw std::move(*error);
    return done.get();  // rethrows the work's own exception, if any
}

}  // namespace amrstitch::bindings
