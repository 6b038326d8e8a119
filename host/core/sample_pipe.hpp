// A session's reader on a thread of its own, its samples taken on the calling thread:
// parsing the text and detecting the poses then share two cores instead of following
// each other (host/README.md, Performance). The samples arrive in the reader's order,
// and the errors as they would one after the other: the reader's after every sample it
// gave before it, the sink's stopping the reader.
#pragma once

#include "core/series.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mpcal
{

// A reader streaming one session: it fills meta (source, units, columns, counts) and
// gives each sample to sink, as stream_text, stream_candump and stream_recording do.
using SessionReader = std::function<void(Series &meta, SampleSink &sink)>;

// Inputs below this size are read on the calling thread: a second thread's start
// costs more than it saves on them.
constexpr uint64_t kPipeMinBytes = 256 << 10;

// Whether the files at paths are all regular files (a pipe's reader could wait for
// data that never comes after the sink has stopped), of at least min_bytes together.
bool regular_files_of(const std::vector<std::string> &paths, uint64_t min_bytes);

// Whether reading the files at paths on a second thread pays: regular files of at least
// kPipeMinBytes, and a second CPU idle to run it (core/parallel.hpp: on a busy machine
// the two threads take turns on one CPU, and the hand-overs make the whole slower than
// one thread).
bool pipe_pays(const std::vector<std::string> &paths);

// Runs read on a second thread and gives its samples to sink here, in order. Before
// sink takes the first sample, meta is the reader's as it stood when it handed over its
// first batch (what a sink may read of it then: the columns, the source, the units,
// which a reader settles before its first sample); once read has returned, as the
// reader left it. An exception of read is rethrown here after sink has
// taken the samples before it; one of sink stops the reader and is rethrown once the
// reader has stopped.
void stream_piped(const SessionReader &read, Series &meta, SampleSink &sink);

} // namespace mpcal
