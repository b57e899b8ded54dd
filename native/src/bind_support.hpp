// What every binding file shares: the numpy array types, the argument shape
// check, the CancelToken and the GIL-free run with progress and cancellation.
// Each subsystem's bindings live in their own bind_*.cpp (bindings.cpp holds
// the module, the common ones and the cutters); the translator of InputError to
// ValueError and Cancelled to intaglio_native.Cancelled is registered once, in
// bindings.cpp.
#pragma once
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <string>

#include "common/errors.hpp"
#include "common/parallel.hpp"

namespace intaglio::bindings {

namespace py = pybind11;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// A flag the UI thread sets to stop a running engine call.
struct CancelToken {
    std::shared_ptr<std::atomic<bool>> flag = std::make_shared<std::atomic<bool>>(false);
    void cancel() { flag->store(true); }
    void reset() { flag->store(false); }
    bool cancelled() const { return flag->load(); }
};

// Checks that `a` is (rows, cols) and names the argument when it is not.
inline void require_shape(const py::array& a, const char* name, py::ssize_t cols) {
    if (a.ndim() != 2 || a.shape(1) != cols) {
        std::string got = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
        got += a.ndim() == 1 ? ",)" : ")";
        throw InputError(std::string(name) + " must have shape (N, " + std::to_string(cols) +
                         "), got " + got);
    }
}

// Runs work() without the GIL on a helper thread while this thread waits,
// calls progress(fraction) with the GIL every 100 ms, and cancels the work
// when the callback returns False, the token is set or Ctrl-C arrives.
template <class Work>
auto run_with_progress(Progress& progress, const py::object& callback,
                       const std::shared_ptr<CancelToken>& token, Work&& work) -> decltype(work()) {
    using Result = decltype(work());
    if (token) progress.attach_cancel_flag(token->flag);
    if (callback.is_none()) {
        py::gil_scoped_release release;
        return work();
    }
    std::future<Result> done;
    {
        py::gil_scoped_release release;
        done = std::async(std::launch::async, std::forward<Work>(work));
    }
    for (;;) {
        std::future_status status;
        {
            py::gil_scoped_release release;
            status = done.wait_for(std::chrono::milliseconds(100));
        }
        if (status == std::future_status::ready) break;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            py::object keep_going = callback(progress.fraction());
            if (!keep_going.is_none() && !keep_going.cast<bool>()) progress.cancel();
        } catch (...) {
            // Stop the worker before letting the Python error out.
            progress.cancel();
            py::gil_scoped_release release;
            done.wait();
            throw;
        }
    }
    callback(1.0);
    py::gil_scoped_release release;
    return done.get();
}

}  // namespace intaglio::bindings
