#include "texkit/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace texkit {

namespace {

int g_threads                   = 0; // 0 = hardware concurrency
thread_local bool t_in_parallel = false;

// A fixed team of threads - 1 workers; the caller of parallel_for is the
// last member. Every worker takes part in every job (a barrier per job), so
// no worker can be left holding a finished job's state.
class Pool {
public:
    explicit Pool(int workers)
    {
        for (int i = 0; i < workers; ++i)
            threads_.emplace_back([this] { work(); });
    }
    ~Pool()
    {
        {
            std::lock_guard<std::mutex> lk(m_);
            stop_ = true;
        }
        wake_.notify_all();
        for (auto& t : threads_)
            t.join();
    }
    int size() const { return int(threads_.size()) + 1; }

    void run(int64_t begin, int64_t end, int64_t chunk,
             const std::function<void(int64_t, int64_t)>& fn)
    {
        {
            std::lock_guard<std::mutex> lk(m_);
            fn_        = &fn;
            end_       = end;
            chunk_     = chunk;
            next_      = begin;
            remaining_ = int(threads_.size());
            error_     = nullptr;
            ++generation_;
        }
        wake_.notify_all();
        take_chunks(fn, end, chunk);
        std::unique_lock<std::mutex> lk(m_);
        finished_.wait(lk, [&] { return remaining_ == 0; });
        if (error_)
            std::rethrow_exception(error_);
    }

private:
    std::vector<std::thread> threads_;
    std::mutex m_;
    std::condition_variable wake_, finished_;
    const std::function<void(int64_t, int64_t)>* fn_ = nullptr;
    int64_t end_ = 0, chunk_ = 1;
    std::atomic<int64_t> next_ { 0 };
    int remaining_       = 0;
    uint64_t generation_ = 0;
    bool stop_           = false;
    std::exception_ptr error_;

    void take_chunks(const std::function<void(int64_t, int64_t)>& fn, int64_t end,
                     int64_t chunk)
    {
        t_in_parallel = true;
        try {
            for (;;) {
                int64_t b = next_.fetch_add(chunk);
                if (b >= end)
                    break;
                fn(b, std::min(b + chunk, end));
            }
        } catch (...) {
            std::lock_guard<std::mutex> lk(m_);
            if (!error_)
                error_ = std::current_exception();
            next_ = end; // the others stop at their next chunk
        }
        t_in_parallel = false;
    }

    void work()
    {
        uint64_t seen = 0;
        for (;;) {
            const std::function<void(int64_t, int64_t)>* fn;
            int64_t end, chunk;
            {
                std::unique_lock<std::mutex> lk(m_);
                wake_.wait(lk, [&] { return stop_ || generation_ != seen; });
                if (stop_)
                    return;
                seen  = generation_;
                fn    = fn_;
                end   = end_;
                chunk = chunk_;
            }
            take_chunks(*fn, end, chunk);
            std::lock_guard<std::mutex> lk(m_);
            if (--remaining_ == 0)
                finished_.notify_all();
        }
    }
};

std::mutex g_pool_mutex; // held for the duration of a job
std::unique_ptr<Pool> g_pool;

} // namespace

void set_threads(int n)
{
    g_threads = std::max(0, n); // the OIIO module reads it when it loads
}

int threads()
{
    if (g_threads > 0)
        return g_threads;
    return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t, int64_t)>& fn,
                  int64_t grain)
{
    if (end <= begin)
        return;
    int n         = threads();
    int64_t count = end - begin;
    if (n <= 1 || count <= grain || t_in_parallel) {
        fn(begin, end);
        return;
    }
    // A second thread's loop while the team is busy (a prefetching reader
    // beside the main loop) runs on its own thread rather than waiting.
    std::unique_lock<std::mutex> lk(g_pool_mutex, std::try_to_lock);
    if (!lk.owns_lock()) {
        fn(begin, end);
        return;
    }
    if (!g_pool || g_pool->size() != n)
        g_pool = std::make_unique<Pool>(n - 1);
    // A few chunks per thread balances uneven rows without much overhead.
    int64_t chunk = std::max<int64_t>(grain, (count + 4 * n - 1) / (4 * n));
    g_pool->run(begin, end, chunk, fn);
}

void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t, int64_t)>& fn,
                  int64_t grain, const Progress& progress)
{
    // Inside another loop's task the caller is a worker: no reports there.
    if (!progress || t_in_parallel || end <= begin) {
        parallel_for(begin, end, fn, grain);
        return;
    }
    const int64_t count = end - begin;
    // A slice gives every thread a grain at least (a 32-row map in 64
    // slices of one row each ran on one thread).
    const int64_t slice =
        std::max<int64_t>({ std::max<int64_t>(grain, 1) * threads(), (count + 63) / 64 });
    for (int64_t b = begin; b < end; b += slice) {
        parallel_for(b, std::min(end, b + slice), fn, grain);
        progress(double(std::min(end, b + slice) - begin) / double(count));
    }
}

} // namespace texkit
