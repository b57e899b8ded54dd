// Work splitting for long engine calls: a pool of std::threads that lives for
// one call, a progress counter the caller can poll, and a cancel flag.
//
// Determinism: work is cut into chunks whose boundaries depend only on the
// problem size, never on the thread count, and each chunk writes only its own
// outputs; so the same input gives the same bits with 1 or 64 threads.
#pragma once
#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>

#include "common/errors.hpp"

namespace intaglio {

// Shared by the worker threads (which advance it and poll for cancellation)
// and the caller's thread (which reads the fraction and may cancel).
class Progress {
public:
    Progress() = default;
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void set_total(std::size_t units) { total_.store(units, std::memory_order_relaxed); }
    void advance(std::size_t units) { done_.fetch_add(units, std::memory_order_relaxed); }
    double fraction() const {
        std::size_t total = total_.load(std::memory_order_relaxed);
        if (total == 0) return 0.0;
        double f = double(done_.load(std::memory_order_relaxed)) / double(total);
        return f < 1.0 ? f : 1.0;
    }

    // An external flag (the Python CancelToken) may be attached; either one stops the work.
    void attach_cancel_flag(std::shared_ptr<std::atomic<bool>> flag) { external_ = std::move(flag); }
    void cancel() { cancelled_.store(true, std::memory_order_relaxed); }
    bool cancelled() const {
        return cancelled_.load(std::memory_order_relaxed) ||
               (external_ && external_->load(std::memory_order_relaxed));
    }
    void throw_if_cancelled() const {
        if (cancelled()) throw Cancelled();
    }

private:
    std::atomic<std::size_t> total_{0};
    std::atomic<std::size_t> done_{0};
    std::atomic<bool> cancelled_{false};
    std::shared_ptr<std::atomic<bool>> external_;
};

// The number of worker threads for a request of `threads` (0 = all cores).
int resolve_thread_count(int threads);

// Run body(begin, end) over [0, n) in chunks of `chunk` items on `threads`
// threads (0 = all cores). Each finished chunk advances `progress` by its size
// (when progress is not null), and cancellation is checked between chunks.
// If bodies throw, the exception of the lowest-numbered failing chunk is
// rethrown after all threads have stopped, so errors are deterministic too.
void parallel_for(std::size_t n, std::size_t chunk, int threads, Progress* progress,
                  const std::function<void(std::size_t begin, std::size_t end)>& body);

}  // namespace intaglio
