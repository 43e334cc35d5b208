#include "poresift/mpi/mpi_collective.hpp"

#include <mpi.h>

#include <climits>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace poresift::mpi {
namespace {

void check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string(what) + ": " + std::string(text, static_cast<std::size_t>(length)));
}

int count_of(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(INT_MAX)) throw std::runtime_error("an MPI message over 2 GiB");
  return static_cast<int>(bytes);
}

constexpr int kMessageTag = 7;

class WorldCollective final : public run::Collective {
 public:
  WorldCollective() {
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
    MPI_Comm node;
    check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
    check(MPI_Comm_size(node, &node_size_), "MPI_Comm_size");
    MPI_Comm_free(&node);
  }
  int rank() const noexcept override { return rank_; }
  int size() const noexcept override { return size_; }
  int node_size() const noexcept override { return node_size_; }

  // The lengths first, then the bytes (MPI_Gatherv takes int counts: a share over 2 GiB is refused).
  std::vector<std::vector<std::uint8_t>> gather(std::span<const std::uint8_t> mine) override {
    const int length = count_of(mine.size());
    std::vector<int> lengths(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
    check(MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    std::vector<int> offsets(lengths.size());
    std::size_t total = 0;
    for (std::size_t r = 0; r < lengths.size(); ++r) {
      offsets[r] = count_of(total);
      total += static_cast<std::size_t>(lengths[r]);
    }
    std::vector<std::uint8_t> all(total);
    check(MPI_Gatherv(mine.data(), length, MPI_BYTE, all.data(), lengths.data(), offsets.data(), MPI_BYTE, 0,
                      MPI_COMM_WORLD),
          "MPI_Gatherv");
    std::vector<std::vector<std::uint8_t>> out(lengths.size());
    for (std::size_t r = 0; r < lengths.size(); ++r)
      out[r].assign(all.begin() + offsets[r], all.begin() + offsets[r] + lengths[r]);
    return out;
  }

  bool any(bool mine) override {
    int in = mine ? 1 : 0, out = 0;
    check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce");
    return out != 0;
  }

  void send(int to, std::span<const std::uint8_t> bytes) override {
    check(MPI_Send(bytes.data(), count_of(bytes.size()), MPI_BYTE, to, kMessageTag, MPI_COMM_WORLD), "MPI_Send");
  }

  std::pair<int, std::vector<std::uint8_t>> receive() override {
    MPI_Status status;
    check(MPI_Probe(MPI_ANY_SOURCE, kMessageTag, MPI_COMM_WORLD, &status), "MPI_Probe");
    return take(status);
  }

  std::optional<std::pair<int, std::vector<std::uint8_t>>> try_receive() override {
    int flag = 0;
    MPI_Status status;
    check(MPI_Iprobe(MPI_ANY_SOURCE, kMessageTag, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    if (flag == 0) return std::nullopt;
    return take(status);
  }

 private:
  std::pair<int, std::vector<std::uint8_t>> take(const MPI_Status& status) {
    int length = 0;
    check(MPI_Get_count(&status, MPI_BYTE, &length), "MPI_Get_count");
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(length));
    check(MPI_Recv(bytes.data(), length, MPI_BYTE, status.MPI_SOURCE, kMessageTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
          "MPI_Recv");
    return {status.MPI_SOURCE, std::move(bytes)};
  }

  int rank_ = 0, size_ = 1, node_size_ = 1;
};

}  // namespace

bool launched() noexcept {
  // Open MPI's mpirun, MPICH/Hydra and Intel MPI (PMI), PMIx launchers (srun --mpi=pmix, prterun).
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}

Session::Session(int& argc, char**& argv) {
  int provided = 0;
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("the MPI library does not support MPI_THREAD_FUNNELED");
  }
  world_ = std::make_shared<WorldCollective>();
}

Session::~Session() {
  world_.reset();
  MPI_Finalize();
}

std::shared_ptr<run::Collective> Session::world() const { return world_; }

void Session::abort(int exit_code) {
  MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::_Exit(exit_code);
}

}  // namespace poresift::mpi
