// Where a process stands in a data-parallel training: its rank, the number of processes, the
// rendezvous address (rank 0's store) and how long a collective may wait. Torch-free.
#pragma once

#include <string>

namespace devo::train {

struct DistributedOptions {
  int rank = 0;
  int world_size = 1;  ///< 1: no group, no network
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  double timeout_s = 300;  ///< the longest any collective (or joining the group) may take

  bool enabled() const { return world_size > 1; }
};

}  // namespace devo::train
