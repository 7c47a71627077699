// impactkit-mpi.so (cli/mpi_plugin.hpp): the MPI side of `mpirun -n R impactkit <study> ...`
// (montecarlo, robustness, bifurcation, basins: analysis/study_runner.hpp). MPI point-to-point
// messages carry each finished record to rank 0 as it finishes, so an interrupted distributed
// run loses only the units still running (or in flight), never a written one. The only translation
// unit of the toolkit that includes <mpi.h>.

#include <mpi.h>

#include <climits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "mpi_plugin.hpp"

namespace impactkit::cli {
namespace {

// Message tags on MPI_COMM_WORLD: a record, and "this rank has sent its last record".
// MPI keeps messages from one sender in order, so a rank's lines all arrive before its kDone.
constexpr int kLineTag = 1, kDoneTag = 2;

// MPI calls are not checked one by one: MPI_COMM_WORLD keeps its default error handler,
// MPI_ERRORS_ARE_FATAL, which aborts the whole job (and mpirun reports it) on any MPI error.
class MpiDistributor final : public analysis::StudyDistributor {
 public:
  MpiDistributor() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks_);
  }
  [[nodiscard]] int rank() const override { return rank_; }
  [[nodiscard]] int ranks() const override { return ranks_; }

  [[nodiscard]] std::string broadcast(const std::string& text) override {
    unsigned long long size = text.size();
    MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    if (size > static_cast<unsigned long long>(INT_MAX))
      throw std::runtime_error("MPI: a broadcast of more than INT_MAX bytes");
    std::string result = rank_ == 0 ? text : std::string(size, '\0');
    MPI_Bcast(result.data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD);
    return result;
  }

  void send(const std::string& line) override {
    if (line.size() > static_cast<std::size_t>(INT_MAX))
      throw std::runtime_error("MPI: a record of more than INT_MAX bytes");
    MPI_Send(line.data(), static_cast<int>(line.size()), MPI_CHAR, 0, kLineTag, MPI_COMM_WORLD);
  }

  void finish() override { MPI_Send(nullptr, 0, MPI_CHAR, 0, kDoneTag, MPI_COMM_WORLD); }

  [[nodiscard]] std::optional<std::string> receive() override {
    for (;;) {
      int arrived = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
      if (!arrived) return std::nullopt;
      int count = 0;
      MPI_Get_count(&status, MPI_CHAR, &count);
      std::string message(static_cast<std::size_t>(count), '\0');
      // Only this thread receives, so the probed message is the one received here.
      MPI_Recv(message.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      if (status.MPI_TAG == kDoneTag) {
        ++finished_;
        continue;
      }
      return message;
    }
  }

  [[nodiscard]] bool othersFinished() const override { return finished_ == ranks_ - 1; }

 private:
  int rank_ = 0, ranks_ = 1;
  int finished_ = 0;  // ranks whose kDoneTag has arrived
};

}  // namespace
}  // namespace impactkit::cli

// The entry points (cli/mpi_plugin.hpp), resolved by name with dlsym: the types are checked by
// the static_asserts against the header's pointer types.
extern "C" impactkit::analysis::StudyDistributor* impactkit_mpi_open_v1() {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("MPI: the library does not provide MPI_THREAD_FUNNELED");
  }
  return new impactkit::cli::MpiDistributor();
}

extern "C" void impactkit_mpi_close_v1(impactkit::analysis::StudyDistributor* distributor) {
  delete distributor;
  MPI_Finalize();
}

static_assert(std::is_same_v<decltype(&impactkit_mpi_open_v1), impactkit::cli::MpiOpenEntry>);
static_assert(std::is_same_v<decltype(&impactkit_mpi_close_v1), impactkit::cli::MpiCloseEntry>);
