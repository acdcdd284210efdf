// The MPI plugin (mpi_plugin.h): samples spread over the ranks mpirun
// started, dynamically, so that slow samples do not leave ranks idle.
//
// Rank 0 hands out chunks of consecutive samples and collects their
// results; it computes samples too, on a second thread, while its main
// thread (the only one that calls MPI: MPI_THREAD_FUNNELED) answers the
// other ranks. Chunks shrink as the work runs out (a chunk is the rest
// over twice the ranks, at least one sample), so a rank walks long runs of
// neighbouring samples in its one session and the last chunks balance the
// end. Every other rank asks for a chunk with the results of its last one
// in the same message. Why by hand: this is MPI's standard self-scheduling
// pattern in a hundred lines over point-to-point messages, not a transport
// or a task farm of our own; a library for it (a master-worker framework)
// is not in Debian.

#include "mpi_plugin.h"

#include "semform/nurbs/error.h"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mpi.h>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace semform::cli::detail {

namespace {

constexpr int kTagAsk = 1;    ///< rank > 0 → 0: the last chunk's results (or its failure), and a request
constexpr int kTagAssign = 2; ///< 0 → rank: the next chunk [begin, end); begin == end: stop

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    throw std::runtime_error(std::string(what) + ": " + std::string(text, static_cast<std::size_t>(len)));
  }
}

/// A chunk's outcome as it travels: its results, or how it failed.
struct Outcome {
  std::size_t begin = 0;
  std::vector<std::string> results;
  MpiSpreadCall::Failure failure = MpiSpreadCall::Failure::None;
  std::string item, message;
};

void put(std::vector<char>& out, std::uint64_t x) {
  const auto* p = reinterpret_cast<const char*>(&x);
  out.insert(out.end(), p, p + sizeof x);
}
void put(std::vector<char>& out, const std::string& s) {
  put(out, static_cast<std::uint64_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

struct Reader {
  const std::vector<char>& in;
  std::size_t at = 0;
  std::uint64_t number() {
    std::uint64_t x = 0;
    if (at + sizeof x > in.size())
      throw std::runtime_error("a truncated message between ranks");
    std::memcpy(&x, in.data() + at, sizeof x);
    at += sizeof x;
    return x;
  }
  std::string text() {
    const std::uint64_t n = number();
    if (n > in.size() - at)
      throw std::runtime_error("a truncated message between ranks");
    std::string s(in.data() + at, static_cast<std::size_t>(n));
    at += static_cast<std::size_t>(n);
    return s;
  }
};

std::vector<char> encode(const Outcome& o) {
  std::vector<char> out;
  put(out, static_cast<std::uint64_t>(o.failure));
  if (o.failure != MpiSpreadCall::Failure::None) {
    put(out, o.item);
    put(out, o.message);
    return out;
  }
  put(out, static_cast<std::uint64_t>(o.begin));
  put(out, static_cast<std::uint64_t>(o.results.size()));
  for (const auto& r : o.results)
    put(out, r);
  return out;
}

Outcome decode(const std::vector<char>& in) {
  Reader r{in};
  Outcome o;
  o.failure = static_cast<MpiSpreadCall::Failure>(r.number());
  if (o.failure != MpiSpreadCall::Failure::None) {
    o.item = r.text();
    o.message = r.text();
    return o;
  }
  o.begin = static_cast<std::size_t>(r.number());
  const std::uint64_t n = r.number();
  for (std::uint64_t i = 0; i < n; ++i)
    o.results.push_back(r.text());
  return o;
}

/// What this rank computed (SEMFORM_MPI_TRACE prints it at the end).
struct Tally {
  std::size_t samples = 0, chunks = 0;
};
Tally tally;

/// Runs a chunk, its exception turned into the outcome's failure.
Outcome runChunk(const validity::ChunkWork& work, std::size_t begin, std::size_t end, int rank) {
  tally.samples += end - begin;
  ++tally.chunks;
  Outcome o;
  o.begin = begin;
  try {
    o.results = work(begin, end);
    if (o.results.size() != end - begin)
      throw std::logic_error("a chunk of " + std::to_string(end - begin) + " samples gave " +
                             std::to_string(o.results.size()) + " results");
  } catch (const InputError& e) {
    o.failure = MpiSpreadCall::Failure::Input;
    o.item = e.item();
    o.message = "rank " + std::to_string(rank) + ": " + e.message();
  } catch (const std::exception& e) {
    o.failure = MpiSpreadCall::Failure::Internal;
    o.message = "rank " + std::to_string(rank) + ": " + e.what();
  }
  return o;
}

/// Rank 0: the chunks, its own worker thread, the answers to the others.
void coordinate(MpiSpreadCall& call, int size) {
  const std::size_t n = call.n;
  std::vector<std::string> results(n);
  std::mutex m;
  std::size_t next = 0;
  Outcome failed; // the first failure
  const auto grab = [&]() -> std::pair<std::size_t, std::size_t> {
    std::lock_guard<std::mutex> lock(m);
    if (next >= n || failed.failure != MpiSpreadCall::Failure::None)
      return {n, n};
    const std::size_t c = std::max<std::size_t>(1, (n - next) / (2 * static_cast<std::size_t>(size)));
    const std::size_t b = next;
    next += c;
    return {b, next};
  };
  const auto store = [&](Outcome&& o) {
    std::lock_guard<std::mutex> lock(m);
    if (o.failure != MpiSpreadCall::Failure::None) {
      if (failed.failure == MpiSpreadCall::Failure::None)
        failed = std::move(o);
      return;
    }
    for (std::size_t i = 0; i < o.results.size(); ++i)
      results[o.begin + i] = std::move(o.results[i]);
  };
  std::thread local([&] {
    for (;;) {
      const auto [b, e] = grab();
      if (b == e)
        return;
      store(runChunk(*call.work, b, e, 0));
    }
  });
  int active = size - 1;
  std::vector<char> buffer;
  while (active > 0) {
    int flag = 0;
    MPI_Status st;
    check(MPI_Iprobe(MPI_ANY_SOURCE, kTagAsk, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
    if (!flag) {
      // The main thread only answers; sleeping between probes leaves the
      // core to the worker thread (a blocking receive would spin on it).
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    int bytes = 0;
    check(MPI_Get_count(&st, MPI_BYTE, &bytes), "MPI_Get_count");
    buffer.resize(static_cast<std::size_t>(bytes));
    check(MPI_Recv(buffer.data(), bytes, MPI_BYTE, st.MPI_SOURCE, kTagAsk, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    store(decode(buffer));
    const auto [b, e] = grab();
    const std::uint64_t range[2] = {b, e};
    check(MPI_Send(range, 2, MPI_UINT64_T, st.MPI_SOURCE, kTagAssign, MPI_COMM_WORLD), "MPI_Send");
    if (b == e)
      --active;
  }
  local.join();
  if (failed.failure != MpiSpreadCall::Failure::None) {
    call.failure = failed.failure;
    call.item = failed.item;
    call.message = failed.message;
    return;
  }
  call.results = std::move(results);
}

/// A rank > 0: asks, computes, answers, until told to stop.
void serve(MpiSpreadCall& call, int rank) {
  Outcome last; // nothing yet: an empty chunk
  for (;;) {
    const std::vector<char> out = encode(last);
    check(MPI_Send(out.data(), static_cast<int>(out.size()), MPI_BYTE, 0, kTagAsk, MPI_COMM_WORLD), "MPI_Send");
    std::uint64_t range[2] = {0, 0};
    check(MPI_Recv(range, 2, MPI_UINT64_T, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    if (range[0] == range[1])
      break;
    last = runChunk(*call.work, static_cast<std::size_t>(range[0]), static_cast<std::size_t>(range[1]), rank);
    if (last.failure != MpiSpreadCall::Failure::None) {
      call.failure = last.failure;
      call.item = last.item;
      call.message = last.message;
    }
  }
}

void spread(MpiSpreadCall& call) {
  int initialised = 0;
  check(MPI_Initialized(&initialised), "MPI_Initialized");
  if (initialised)
    throw std::logic_error("MPI was initialised before: one spread per process");
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  try {
    check(MPI_Comm_rank(MPI_COMM_WORLD, &call.rank), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &call.size), "MPI_Comm_size");
    if (call.size == 1) {
      Outcome o = runChunk(*call.work, 0, call.n, 0);
      call.failure = o.failure;
      call.item = o.item;
      call.message = o.message;
      if (o.failure == MpiSpreadCall::Failure::None)
        call.results = std::move(o.results);
    } else if (call.rank == 0) {
      coordinate(call, call.size);
    } else {
      serve(call, call.rank);
    }
  } catch (...) {
    MPI_Abort(MPI_COMM_WORLD, 3); // a rank that cannot go on would leave the others waiting
    throw;
  }
  if (const char* trace = std::getenv("SEMFORM_MPI_TRACE"); trace && *trace && std::string(trace) != "0")
    std::fprintf(stderr, "semform: rank %d of %d computed %zu samples in %zu chunks\n", call.rank, call.size,
                 tally.samples, tally.chunks);
  check(MPI_Finalize(), "MPI_Finalize");
}

} // namespace

} // namespace semform::cli::detail

extern "C" __attribute__((visibility("default"))) void semform_mpi_spread(semform::cli::detail::MpiSpreadCall* call) {
  try {
    semform::cli::detail::spread(*call);
  } catch (const std::exception& e) {
    call->failure = semform::cli::detail::MpiSpreadCall::Failure::Internal;
    call->message = e.what();
  }
}
