#include "common/parallel.hpp"

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace intaglio {

int resolve_thread_count(int threads) {
    if (threads > 0) return threads;
    unsigned hw = std::thread::hardware_concurrency();
    return hw == 0 ? 1 : int(hw);
}

void parallel_for(std::size_t n, std::size_t chunk, int threads, Progress* progress,
                  const std::function<void(std::size_t, std::size_t)>& body) {
    if (n == 0) return;
    if (chunk == 0) chunk = 1;
    const std::size_t chunk_count = (n + chunk - 1) / chunk;
    const int workers = int(std::min<std::size_t>(std::size_t(resolve_thread_count(threads)), chunk_count));

    std::atomic<std::size_t> next_chunk{0};
    std::mutex error_mutex;
    std::size_t error_chunk = chunk_count;  // lowest failing chunk so far
    std::exception_ptr error;
    std::atomic<bool> failed{false};

    auto work = [&]() {
        for (;;) {
            if (failed.load(std::memory_order_relaxed)) return;
            if (progress && progress->cancelled()) return;
            std::size_t c = next_chunk.fetch_add(1, std::memory_order_relaxed);
            if (c >= chunk_count) return;
            std::size_t begin = c * chunk;
            std::size_t end = std::min(n, begin + chunk);
            try {
                body(begin, end);
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (c < error_chunk) {
                    error_chunk = c;
                    error = std::current_exception();
                }
                failed.store(true, std::memory_order_relaxed);
                return;
            }
            if (progress) progress->advance(end - begin);
        }
    };

    if (workers <= 1) {
        work();
    } else {
        std::vector<std::thread> pool;
        pool.reserve(std::size_t(workers - 1));
        for (int i = 1; i < workers; ++i) pool.emplace_back(work);
        work();
        for (auto& t : pool) t.join();
    }
    if (error) std::rethrow_exception(error);
    if (progress) progress->throw_if_cancelled();
}

}  // namespace intaglio
