#include "core/sample_pipe.hpp"

#include "core/parallel.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <sys/stat.h>
#include <type_traits>
#include <utility>
#include <vector>

namespace mpcal
{

bool regular_files_of(const std::vector<std::string> &paths, uint64_t min_bytes)
{
	uint64_t bytes = 0;
	for (const auto &p : paths) {
		struct stat st {
		};
		if (::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
			return false;
		bytes += static_cast<uint64_t>(st.st_size);
	}
	return bytes >= min_bytes;
}

bool pipe_pays(const std::vector<std::string> &paths)
{
	return regular_files_of(paths, kPipeMinBytes) && idle_cpus() >= 2;
}

namespace
{

// Thrown through the reader when the sink has failed: not a std::exception, so no
// reader's handler takes it for one of its own errors.
struct ReaderStopped {
};

// 64 KiB of samples a batch: few hand-overs (one per 1 024 samples), and the batches'
// pages stay few and hot. Six of them let the reader run 6 144 samples (0.3-0.5 ms of
// parsing) ahead, so that a step of the sink's idle work (up to 0.25 ms) or a burst of
// the detector's (its start) does not hold the reader.
constexpr size_t kBatchSamples = 1024;
constexpr size_t kBatches = 6;

// Either side waits up to this long for the other without sleeping: a thread asleep on a
// condition variable is woken through the kernel, which on a VM whose other vCPU has
// halted took tens of microseconds a batch, as long as the batch itself; a batch takes
// 50-90 us to parse.
constexpr auto kSpin = std::chrono::microseconds(100);

inline void cpu_relax()
{
#if defined(__x86_64__) || defined(__i386__)
	__builtin_ia32_pause();
#elif defined(__aarch64__)
	asm volatile("yield");
#endif
}

// One side's spinning: true once ready() is, within kSpin. A spin that ran out means the
// other side is slower than a batch or without a CPU: the next kRestAfterMiss waits
// then sleep at once, so that a CPU turned busy since the start is not taken from it.
class Spinner
{
      public:
	template <class Ready> bool until(Ready ready)
	{
		if (rest_ > 0) {
			--rest_;
			return ready();
		}
		const auto end = std::chrono::steady_clock::now() + kSpin;
		for (;;) {
			for (int i = 0; i < 64; ++i) {
				if (ready())
					return true;
				cpu_relax();
			}
			if (std::chrono::steady_clock::now() >= end) {
				rest_ = kRestAfterMiss;
				return ready();
			}
		}
	}

      private:
	static constexpr int kRestAfterMiss = 16;
	int rest_ = 0;
};

// The batches are slots of one array, filled by the reader and taken by the sink in
// turn: the reader fills slot published % kBatches while fewer than kBatches are
// published and not yet released by the sink.
class Pipe : public SampleSink
{
      public:
	// The slots' storage is not initialised: the reader constructs each sample where
	// it goes, so the pages are first touched as it fills them, in the time the
	// detector takes to start, not all before the reader has begun.
	Pipe() : slots_(new SampleStorage[kBatches * kBatchSamples])
	{
		filling_ = slot(0);
	}

	// The reader's side.
	void add(const SessionSample &x) override
	{
		new (filling_ + filled_) SessionSample(x); // trivially destructible: none to end
		if (++filled_ == kBatchSamples)
			hand_over();
	}

	void run_reader(const SessionReader &read)
	{
		try {
			read(produced_, *this);
			std::lock_guard<std::mutex> lock(m_);
			if (filled_ > 0)
				publish();
			set_done();
		} catch (const ReaderStopped &) {
			std::lock_guard<std::mutex> lock(m_);
			set_done();
		} catch (...) {
			std::lock_guard<std::mutex> lock(m_);
			if (filled_ > 0 && !stop_)
				publish();
			error_ = std::current_exception();
			set_done();
		}
		full_cv_.notify_one();
	}

	// The sink's side: the next batch, after releasing the one taken before; false
	// when the reader is done and every batch taken. Until one is ready the sink may
	// do its own work (SampleSink::idle_work).
	bool take(const SessionSample *&batch, size_t &n, Series &meta, SampleSink &sink)
	{
		std::unique_lock<std::mutex> lock(m_);
		if (released_ < taken_) {
			++released_;
			released_seen_.store(released_, std::memory_order_release);
			free_cv_.notify_one();
		}
		// While the reader is behind, the sink's own work takes the wait, else a spin,
		// else sleep.
		while (!(published_ > taken_ || done_)) {
			lock.unlock();
			const bool ready = sink.idle_work() || sink_spin_.until([&] {
				return published_seen_.load(std::memory_order_acquire) > taken_ ||
				       over_.load(std::memory_order_acquire);
			});
			lock.lock();
			if (!ready)
				full_cv_.wait(lock, [&] { return published_ > taken_ || done_; });
		}
		if (published_ == taken_)
			return false;
		const size_t slot = taken_ % kBatches;
		batch = this->slot(slot);
		n = slot_n_[slot];
		++taken_;
		if (!meta_given_) {
			meta = first_meta_;
			meta_given_ = true;
		}
		return true;
	}

	void stop()
	{
		{
			std::lock_guard<std::mutex> lock(m_);
			stop_ = true;
			over_.store(true, std::memory_order_release);
		}
		free_cv_.notify_one();
	}

	// After the reader's thread has ended.
	void finish(Series &meta)
	{
		if (error_)
			std::rethrow_exception(error_);
		meta = std::move(produced_);
	}

      private:
	// With m_ held: the slot being filled goes to the sink.
	void publish()
	{
		if (published_ == 0)
			first_meta_ = produced_;
		slot_n_[published_ % kBatches] = filled_;
		++published_;
		published_seen_.store(published_, std::memory_order_release);
		filled_ = 0;
	}

	// With m_ held.
	void set_done()
	{
		done_ = true;
		over_.store(true, std::memory_order_release);
	}

	void hand_over()
	{
		std::unique_lock<std::mutex> lock(m_);
		if (stop_)
			throw ReaderStopped();
		publish();
		full_cv_.notify_one();
		if (published_ - released_ >= kBatches && !stop_) {
			lock.unlock();
			reader_spin_.until([&] {
				return published_ - released_seen_.load(std::memory_order_acquire) <
				           kBatches ||
				       over_.load(std::memory_order_acquire);
			});
			lock.lock();
		}
		free_cv_.wait(lock, [&] { return published_ - released_ < kBatches || stop_; });
		if (stop_)
			throw ReaderStopped();
		filling_ = slot(published_ % kBatches);
	}

	using SampleStorage = std::aligned_storage_t<sizeof(SessionSample), alignof(SessionSample)>;
	static_assert(std::is_trivially_destructible<SessionSample>::value,
	              "samples are constructed over the ones before in a slot");
	SessionSample *slot(size_t k) const
	{
		return reinterpret_cast<SessionSample *>(slots_.get() + k * kBatchSamples);
	}

	std::unique_ptr<SampleStorage[]> slots_;
	SessionSample *filling_; // the reader's own
	size_t filled_ = 0;      // the reader's own
	Series produced_;        // the reader's own until it has ended
	std::mutex m_;           // guards what follows
	std::condition_variable full_cv_, free_cv_;
	size_t published_ = 0, taken_ = 0, released_ = 0;
	// published_, released_ and done_ || stop_ as the other side's spin reads them
	std::atomic<size_t> published_seen_{0}, released_seen_{0};
	std::atomic<bool> over_{false};
	Spinner sink_spin_, reader_spin_; // each side's own
	size_t slot_n_[kBatches] = {};
	Series first_meta_;
	bool meta_given_ = false, done_ = false, stop_ = false;
	std::exception_ptr error_;
};

} // namespace

void stream_piped(const SessionReader &read, Series &meta, SampleSink &sink)
{
	Pipe pipe;
	BesideThread reader([&] { pipe.run_reader(read); }, "mpcal-reader");
	if (!reader.running()) { // no thread to be had: the same, on this one
		read(meta, sink);
		return;
	}
	try {
		const SessionSample *batch = nullptr;
		size_t n = 0;
		while (pipe.take(batch, n, meta, sink))
			sink.add_batch(batch, n);
	} catch (...) {
		pipe.stop();
		reader.join();
		throw;
	}
	reader.join();
	pipe.finish(meta);
}

} // namespace mpcal
