#pragma once
// What a run spread over several processes asks of them: the few collective operations of a
// percolation run split by its fines (percolation/run.hpp) and the messages of reproduce's case
// dispatch (reproduce/reproduce.hpp). poresift_mpi implements it on an MPI communicator
// (mpi/mpi_collective.hpp); the library itself never includes MPI, so that it builds and runs
// without it, and a front end without MPI passes nothing (one process, as before).
//
// Every rank calls the collective operations (gather, any) in the same order; a message is bytes,
// which the caller packs.
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace poresift::run {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const noexcept = 0;
  virtual int size() const noexcept = 0;
  // The ranks on this rank's node (including itself): how many share its cores.
  virtual int node_size() const noexcept = 0;

  // Every rank's bytes, in rank order, on rank 0; an empty list on the others.
  virtual std::vector<std::vector<std::uint8_t>> gather(std::span<const std::uint8_t> mine) = 0;
  // Whether `mine` is true on any rank, on every rank.
  virtual bool any(bool mine) = 0;

  // Point to point: bytes to one rank; the next message from any rank with its sender, waiting
  // for it or not (none yet: nullopt).
  virtual void send(int to, std::span<const std::uint8_t> bytes) = 0;
  virtual std::pair<int, std::vector<std::uint8_t>> receive() = 0;
  virtual std::optional<std::pair<int, std::vector<std::uint8_t>>> try_receive() = 0;
};

}  // namespace poresift::run
