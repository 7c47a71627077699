#include "impactkit/analysis/study_runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/laws/errors.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

namespace fs = std::filesystem;
using nlohmann::json;

int maxStudyThreads() {
  return 4 * std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

namespace {

// How long the thread that talks to the other ranks sleeps between polls when nothing happens:
// short against a unit (~ms), long enough that polling takes no measurable CPU from the workers.
constexpr std::chrono::milliseconds kPollInterval{2};

// Messages from the other ranks to the root: a record ('R' line '\n' side) or the failure that
// stopped that rank ('I' an I/O failure, 'E' any other), its message after the letter.
std::string encodeRecord(const StudyRecord& r) {
  return "R" + r.line + "\n" + r.side;
}

StudyRecord decodeRecord(const std::string& m) {
  StudyRecord r;
  const auto nl = m.find('\n');
  r.line = m.substr(1, nl == std::string::npos ? std::string::npos : nl - 1);
  if (nl != std::string::npos) r.side = m.substr(nl + 1);
  return r;
}

// A failure as a message every rank can rethrow with its kind and text.
json failureMessage(std::exception_ptr failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const laws::InputError& e) {
    return {{"invalid", e.message()}, {"field", e.field()}};
  } catch (const std::invalid_argument& e) {
    return {{"invalid", e.what()}, {"field", ""}};
  } catch (const core::IoError& e) {
    return {{"io_error", e.what()}};
  } catch (const std::exception& e) {
    return {{"error", e.what()}};
  } catch (...) {
    return {{"error", "unknown failure"}};
  }
}

// A failure of another rank, sent to the root as 'I' (I/O) or 'E' (any other) and its text.
std::string failureLine(std::exception_ptr failure) {
  const json f = failureMessage(std::move(failure));
  if (f.contains("io_error")) return "I" + f["io_error"].get<std::string>();
  return "E" + (f.contains("error") ? f["error"] : f["invalid"]).get<std::string>();
}

void throwIfFailure(const json& m) {
  if (m.contains("invalid"))
    throw laws::InputError(m["field"].get<std::string>(), m["invalid"].get<std::string>());
  if (m.contains("io_error")) throw core::IoError(m["io_error"].get<std::string>());
  if (m.contains("error")) throw std::runtime_error(m["error"].get<std::string>());
}

}  // namespace

struct StudyRunner::State {
  std::ofstream results, side;
  std::exception_ptr failure;  // stops the run; thrown by run() or finish()
  StudyRunStats stats;
};

StudyRunner::StudyRunner(StudyRunnerOptions options)
    : o_(std::move(options)), state_(std::make_unique<State>()) {}

StudyRunner::~StudyRunner() = default;

fs::path StudyRunner::resultsPath() const {
  return o_.out / o_.results;
}

fs::path StudyRunner::sidePath() const {
  return o_.out / o_.side;
}

void StudyRunner::rewriteResults(const std::vector<std::string>& lines) const {
  std::string text = o_.header;
  for (const auto& l : lines) text += l + "\n";
  writeFileAtomically(resultsPath(), text);
}

void StudyRunner::rewriteSide(const std::string& text) const {
  writeFileAtomically(sidePath(), o_.side_header + text);
}

void StudyRunner::resumeResults(StudyUnits& units) const {
  // Streamed line by line (a study may hold millions of lines): the study reads each one; the
  // numbers of the lines it does not keep are noted, and the file is cut or rewritten after.
  const fs::path path = resultsPath();
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::uintmax_t size = 0, last_start = 0;  // bytes read; where the last line starts
  std::vector<std::size_t> dropped;         // 1-based line numbers
  bool unterminated = false;                // the last line has no newline (cut just before it)
  std::size_t count = 0;                    // lines
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    count = number;
    unterminated = in.eof();
    last_start = size;
    size += line.size() + (unterminated ? 0 : 1);
    if (number == 1 && !o_.header.empty()) {
      if (line + "\n" != o_.header) dropped.push_back(number);
      continue;
    }
    if (line.empty()) continue;
    const bool last = unterminated || in.peek() == std::char_traits<char>::eof();
    bool keep = false;
    try {
      keep = units.resumeLine(line, fmt::format("{}:{}", path.string(), number));
    } catch (const std::exception&) {
      // Lines are written whole and flushed, so only a kill during the write itself can leave a
      // torn last line: drop it (its unit simply runs again).
      if (!last) throw;
    }
    if (!keep) dropped.push_back(number);
  }
  in.close();
  if (dropped.empty()) {
    if (unterminated) std::ofstream(path, std::ios::app) << "\n";  // complete a whole last line
    return;
  }
  if (dropped.size() == 1 && dropped.front() == count && (count > 1 || o_.header.empty())) {
    // Only the last line goes: cut it, or the next line appended would continue it.
    fs::resize_file(path, last_start);
    return;
  }
  // Lines in the middle go (a study that skips what is not its own): the kept ones are copied
  // to a temporary beside the file, which then replaces it.
  const fs::path tmp = path.string() + ".resume-tmp";
  {
    std::ifstream src(path, std::ios::binary);
    std::ofstream dst(tmp, std::ios::binary | std::ios::trunc);
    if (!dst) throw core::IoError(tmp.string() + ": cannot be written");
    dst << o_.header;
    std::size_t next = 0;
    for (std::size_t number = 1; std::getline(src, line); ++number) {
      if (number == 1 && !o_.header.empty()) {
        if (next < dropped.size() && dropped[next] == 1) ++next;
        continue;
      }
      if (next < dropped.size() && dropped[next] == number) {
        ++next;
        continue;
      }
      dst << line << "\n";
    }
    dst.close();
    if (!dst) throw core::IoError(tmp.string() + ": cannot be written");
  }
  fs::rename(tmp, path);
}

StudyRunStats StudyRunner::run(StudyUnits& units) {
  StudyDistributor* const dist = o_.distributor;
  const int rank = dist ? dist->rank() : 0, ranks = dist ? dist->ranks() : 1;
  const bool root = rank == 0;
  const fs::path results_path = resultsPath(), study_path = o_.out / o_.fingerprint_file;
  auto& st = *state_;
  st.stats.ranks = ranks;
  st.stats.root = root;
  st.stats.threads = o_.threads > 0 ? o_.threads : std::max(1, maxStudyThreads() / 4);

  // The root starts the study; a failure there must reach every rank (the others would wait in
  // the broadcast forever otherwise), so it travels as a message and is thrown everywhere.
  json start = json::object();
  std::string resume_state;
  if (root) {
    try {
      if (!o_.resume && fs::exists(results_path))
        throw laws::InputError(o_.out_field, results_path.string() + o_.exists_hint);
      if (o_.resume && (fs::exists(results_path) || fs::exists(study_path)))
        checkFingerprint(o_.fingerprint, o_.out, study_path, results_path);
      // The study owns its directory: every file it writes goes (the results, the side file
      // and study.json stay on resume: they are the study being continued).
      std::vector<std::string> files = o_.files;
      if (o_.resume)
        std::erase_if(files, [&](const std::string& f) {
          return f == o_.results || f == o_.fingerprint_file || (!o_.side.empty() && f == o_.side);
        });
      prepareOutputDirectory(o_.out, files);
      if (!fs::exists(study_path)) writeFileAtomically(study_path, o_.fingerprint.dump(2) + "\n");
      if (o_.resume && fs::exists(results_path)) resumeResults(units);
      if (o_.resume && !o_.side.empty() && fs::exists(sidePath())) {
        // The side file's rows after its header, as far as the study keeps them (its last row
        // only when whole).
        std::ifstream in(sidePath(), std::ios::binary);
        std::string row, text;
        std::getline(in, row);
        while (std::getline(in, row))
          if (!in.eof() && units.keepSideRow(row)) text += row + "\n";
        in.close();
        rewriteSide(text);
      }
      if (!o_.header.empty() && !fs::exists(results_path))
        writeFileAtomically(results_path, o_.header);
      if (!o_.side.empty() && !fs::exists(sidePath()))
        writeFileAtomically(sidePath(), o_.side_header);
      if (!o_.side.empty()) {
        st.side.open(sidePath(), std::ios::app);
        if (!st.side) throw core::IoError(sidePath().string() + ": cannot open for appending");
      }
      st.results.open(results_path, std::ios::app);
      if (!st.results) throw core::IoError(results_path.string() + ": cannot open for appending");
      if (dist) resume_state = units.resumeState();
    } catch (...) {
      start = failureMessage(std::current_exception());
    }
  }
  if (dist) {
    start = json::parse(dist->broadcast(root ? start.dump() : ""));
    throwIfFailure(start);
    resume_state = dist->broadcast(resume_state);
    if (!root) units.adoptResumeState(resume_state);
  } else {
    throwIfFailure(start);
  }

  // Every rank lists the same units; rank r takes positions r, r + R, ...
  const std::size_t planned = units.plan(st.stats.threads * ranks);
  std::vector<std::size_t> mine;
  for (std::size_t k = static_cast<std::size_t>(rank); k < planned;
       k += static_cast<std::size_t>(ranks))
    mine.push_back(k);
  units.assign(mine);
  const std::size_t total = units.pendingRecords();

  std::mutex mutex;  // the files, `written`, the outbox and the failure
  std::size_t written = 0;
  if (root && o_.on_progress && total > 0) o_.on_progress(0, total);
  std::atomic<bool> failed{false}, interrupted{false};
  auto fail = [&](std::exception_ptr e) {  // under `mutex`
    if (!st.failure) st.failure = std::move(e);
    failed = true;
  };
  // Appends one finished record (the root) after the study has kept it.
  auto write = [&](StudyRecord& r) {  // under `mutex`
    if (st.failure) return;
    try {
      if (!units.accept(r)) return;
      if (!r.side.empty()) st.side << r.side << std::flush;
      r.line += '\n';  // one write of the whole line with its newline: a whole line, or nothing
      st.results << r.line << std::flush;
      if (!st.results || (!r.side.empty() && !st.side))
        throw core::IoError(results_path.string() + ": cannot append");
      ++written;
      if (o_.on_progress) o_.on_progress(written, total);
    } catch (...) {
      fail(std::current_exception());
    }
  };
  // Not the root: finished records wait here until the calling thread sends them.
  std::deque<std::string> outbox;
  std::condition_variable outbox_cv;
  std::atomic<std::size_t> cursor{0};
  std::atomic<int> active{0};
  const std::function<bool(StudyRecord)> emit = [&](StudyRecord r) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (root) {
      write(r);
    } else {
      outbox.push_back(encodeRecord(r));
    }
    outbox_cv.notify_one();
    return !failed.load();
  };
  auto worker = [&] {
    for (;;) {
      if (failed.load()) break;
      const std::size_t c = cursor.fetch_add(1);
      if (c >= mine.size()) break;
      if (o_.stop && o_.stop->load()) {
        interrupted = true;
        break;
      }
      try {
        if (!units.run(mine[c], emit)) {
          interrupted = true;
          break;
        }
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        fail(std::current_exception());
        break;
      }
    }
    const std::lock_guard<std::mutex> lock(mutex);
    --active;
    outbox_cv.notify_one();
  };
  const auto started = std::chrono::steady_clock::now();
  const int threads =
      std::min<int>(st.stats.threads, std::max<int>(1, static_cast<int>(mine.size())));
  active = threads;
  std::vector<std::thread> pool;
  if (threads <= 1 && !dist) {
    worker();
  } else {
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  }
  if (dist) {
    // This thread talks to the other ranks while the workers compute. It waits on the outbox
    // with a short timeout instead of spinning, so that it takes no core from the workers.
    // Once this rank's workers are done (the root may still wait for others), the wait is
    // a plain 2 ms sleep: nothing wakes it any more.
    bool workers_done = false;
    for (;;) {
      std::vector<std::string> to_send;
      {
        std::unique_lock<std::mutex> lock(mutex);
        outbox_cv.wait_for(lock, kPollInterval, [&] {
          return !outbox.empty() || (!workers_done && active.load() == 0);
        });
        workers_done = active.load() == 0;
        to_send.assign(std::make_move_iterator(outbox.begin()),
                       std::make_move_iterator(outbox.end()));
        outbox.clear();
        if (workers_done && !root && st.failure) {
          to_send.push_back(failureLine(st.failure));
        }
      }
      for (const auto& m : to_send) dist->send(m);
      if (root) {
        while (auto m = dist->receive()) {
          const std::lock_guard<std::mutex> lock(mutex);
          if (!m->empty() && m->front() == 'R') {
            StudyRecord r = decodeRecord(*m);
            write(r);
          } else if (!m->empty() && m->front() == 'I') {
            fail(std::make_exception_ptr(core::IoError(m->substr(1))));
          } else {
            fail(std::make_exception_ptr(std::runtime_error(m->substr(1))));
          }
        }
      }
      if (workers_done) {
        if (!root) {
          dist->finish();
          break;
        }
        if (dist->othersFinished()) break;
      }
    }
  }
  for (auto& t : pool) t.join();
  st.stats.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  st.stats.written = written;
  st.stats.interrupted = interrupted.load();
  if (root) {
    if (st.results.is_open()) {
      st.results.close();
      if (!st.results && !st.failure)
        st.failure =
            std::make_exception_ptr(core::IoError(results_path.string() + ": write failed"));
    }
    if (st.side.is_open()) st.side.close();
  }
  if (!dist && st.failure) std::rethrow_exception(st.failure);
  return st.stats;
}

json StudyRunner::finish(const std::function<json()>& root_work) {
  StudyDistributor* const dist = o_.distributor;
  auto& st = *state_;
  if (!dist) {
    if (st.failure) std::rethrow_exception(st.failure);
    return root_work();
  }
  // The root's outcome (or its failure) reaches every rank.
  json message;
  if (dist->rank() == 0) {
    try {
      if (st.failure) std::rethrow_exception(st.failure);
      message = {{"value", root_work()}};
    } catch (...) {
      message = failureMessage(std::current_exception());
    }
  }
  message = json::parse(dist->broadcast(dist->rank() == 0 ? message.dump() : ""));
  throwIfFailure(message);
  return message["value"];
}

}  // namespace impactkit::analysis
