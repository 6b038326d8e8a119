#include "core/sample_pipe.hpp"

#include "core/parallel.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <sys/stat.h>
#include <system_error>
#include <thread>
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
	return regular_files_of(paths, kPipeMinBytes) && usable_cpus() >= 2;
}

namespace
{

// Thrown through the reader when the sink has failed: not a std::exception, so no
// reader's handler takes it for one of its own errors.
struct ReaderStopped {
};

// 64 KiB of samples a batch: few hand-overs (one per 1 024 samples), and the three
// buffers' pages stay few and hot.
constexpr size_t kBatchSamples = 1024;
constexpr size_t kBuffers = 3;

class Pipe : public SampleSink
{
      public:
	Pipe()
	{
		for (size_t k = 1; k < kBuffers; ++k)
			free_.emplace_back();
		filling_.reserve(kBatchSamples);
	}

	// The reader's side.
	void add(const SessionSample &x) override
	{
		filling_.push_back(x);
		if (filling_.size() == kBatchSamples)
			hand_over();
	}

	void run_reader(const SessionReader &read)
	{
		try {
			read(produced_, *this);
			std::lock_guard<std::mutex> lock(m_);
			if (!filling_.empty())
				push(std::move(filling_));
			done_ = true;
		} catch (const ReaderStopped &) {
			std::lock_guard<std::mutex> lock(m_);
			done_ = true;
		} catch (...) {
			std::lock_guard<std::mutex> lock(m_);
			if (!filling_.empty() && !stop_)
				push(std::move(filling_));
			error_ = std::current_exception();
			done_ = true;
		}
		full_cv_.notify_one();
	}

	// The sink's side: false when the reader is done and every batch taken.
	bool take(std::vector<SessionSample> &batch, Series &meta)
	{
		std::unique_lock<std::mutex> lock(m_);
		if (batch.capacity() > 0) { // the batch taken before
			batch.clear();
			free_.push_back(std::move(batch));
			free_cv_.notify_one();
		}
		full_cv_.wait(lock, [&] { return !full_.empty() || done_; });
		if (full_.empty())
			return false;
		batch = std::move(full_.front());
		full_.pop_front();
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
	// With m_ held.
	void push(std::vector<SessionSample> &&batch)
	{
		if (!first_meta_taken_) {
			first_meta_ = produced_;
			first_meta_taken_ = true;
		}
		full_.push_back(std::move(batch));
	}

	void hand_over()
	{
		std::unique_lock<std::mutex> lock(m_);
		if (stop_)
			throw ReaderStopped();
		push(std::move(filling_));
		full_cv_.notify_one();
		free_cv_.wait(lock, [&] { return !free_.empty() || stop_; });
		if (stop_)
			throw ReaderStopped();
		filling_ = std::move(free_.back());
		free_.pop_back();
		filling_.clear();
		filling_.reserve(kBatchSamples);
	}

	std::mutex m_;
	std::condition_variable full_cv_, free_cv_;
	std::deque<std::vector<SessionSample>> full_;
	std::vector<std::vector<SessionSample>> free_;
	std::vector<SessionSample> filling_; // the reader's own
	Series produced_;                    // the reader's own until it has ended
	Series first_meta_;
	bool first_meta_taken_ = false, meta_given_ = false;
	bool done_ = false, stop_ = false;
	std::exception_ptr error_;
};

} // namespace

void stream_piped(const SessionReader &read, Series &meta, SampleSink &sink)
{
	Pipe pipe;
	std::thread reader;
	try {
		reader = std::thread([&] { pipe.run_reader(read); });
	} catch (const std::system_error &) { // no thread to be had: the same, on this one
		read(meta, sink);
		return;
	}
	try {
		std::vector<SessionSample> batch;
		while (pipe.take(batch, meta))
			for (const SessionSample &x : batch)
				sink.add(x);
	} catch (...) {
		pipe.stop();
		reader.join();
		throw;
	}
	reader.join();
	pipe.finish(meta);
}

} // namespace mpcal
