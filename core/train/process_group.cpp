#include "core/train/process_group.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "core/common/error.h"

namespace devo::train {
namespace {

constexpr int64_t kBucketBytes = 32 << 20;

std::chrono::milliseconds Milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

bool IsLoopback(const std::string& address) {
  return address == "localhost" || address.rfind("127.", 0) == 0 || address == "::1";
}

// The network device Gloo's pairs bind to: the loopback interface when the whole group is on
// this machine; GLOO_SOCKET_IFNAME's interface when set (as PyTorch honours it); otherwise
// the address this machine's host name resolves to.
std::shared_ptr<::gloo::transport::Device> MakeDevice(const std::string& master) {
  if (const char* interface = std::getenv("GLOO_SOCKET_IFNAME"); interface && *interface) {
    return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  }
  if (IsLoopback(master)) return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

// The first line of a LibTorch message (it appends a C++ backtrace).
std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

class GroupSum : public net::CrossProcessSum {
 public:
  explicit GroupSum(ProcessGroup* group) : group_(group) {}
  void SumInPlace(torch::Tensor& tensor) override { group_->SumInPlace(tensor); }

 private:
  ProcessGroup* group_;
};

}  // namespace

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;
};

ProcessGroup::ProcessGroup(const DistributedOptions& options) : options_(options) {
  if (options.world_size < 1 || options.rank < 0 || options.rank >= options.world_size) {
    throw ConfigError("--rank", 0,
                      fmt::format("rank {} does not exist in a group of {} (ranks are 0..{})",
                                  options.rank, options.world_size, options.world_size - 1));
  }
  if (options.master_port < 1 || options.master_port > 65535) {
    throw ConfigError("--master-port", 0,
                      fmt::format("{} is not a TCP port (1..65535)", options.master_port));
  }
  if (!(options.timeout_s > 0)) {
    throw ConfigError("--dist-timeout", 0, "must be a positive number of seconds");
  }
  impl_ = std::make_unique<Impl>();
  const std::string where = fmt::format("{}:{}", options.master_addr, options.master_port);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(options.master_port);
    so.isServer = options.rank == 0;
    so.numWorkers = static_cast<size_t>(options.world_size);
    so.waitWorkers = true;
    so.timeout = Milliseconds(options.timeout_s);
    impl_->store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, so);
    auto go = c10d::ProcessGroupGloo::Options::create(Milliseconds(options.timeout_s));
    go->devices.push_back(MakeDevice(options.master_addr));
    go->threads = 1;
    impl_->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, options.rank,
                                                              options.world_size, go);
  } catch (const std::exception& e) {
    throw PeerError(fmt::format(
        "rank {} of {}: the training group did not form at {} within {} s (is every rank "
        "started with the same --world-size, --master-addr and --master-port, and is the "
        "port free on rank 0?): {}",
        options.rank, options.world_size, where, options.timeout_s, FirstLine(e.what())));
  }
}

ProcessGroup::~ProcessGroup() = default;

void ProcessGroup::Wait(const char* what, const std::function<void()>& run) {
  if (broken()) throw PeerError(failure_);
  try {
    run();
  } catch (const std::exception& e) {
    failure_ = fmt::format(
        "rank {} of {}: the training group broke during {} (another rank stopped, hung "
        "longer than --dist-timeout {} s, or cannot be reached): {}",
        options_.rank, options_.world_size, what, options_.timeout_s, FirstLine(e.what()));
    throw PeerError(failure_);
  }
}

void ProcessGroup::SumInPlace(torch::Tensor& tensor) {
  TORCH_CHECK(tensor.is_contiguous(), "ProcessGroup::SumInPlace needs a contiguous tensor");
  Wait("a sum", [&] {
    std::vector<at::Tensor> t{tensor};
    impl_->gloo->allreduce(t)->wait();
  });
}

torch::Tensor ProcessGroup::Sum(const torch::Tensor& tensor) {
  torch::Tensor copy = tensor.detach().contiguous().clone();
  SumInPlace(copy);
  return copy;
}

void ProcessGroup::SumGradients(torch::nn::Module& module) {
  std::vector<torch::Tensor> grads;
  for (const auto& p : module.parameters()) {
    if (p.grad().defined()) grads.push_back(p.grad());
  }
  SumInPlace(grads);
}

void ProcessGroup::SumInPlace(const std::vector<torch::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  size_t begin = 0;
  while (begin < tensors.size()) {
    // One bucket: consecutive tensors of one dtype up to kBucketBytes (at least one tensor).
    size_t end = begin;
    int64_t bytes = 0;
    while (end < tensors.size() && tensors[end].scalar_type() == tensors[begin].scalar_type() &&
           (end == begin || bytes + tensors[end].nbytes() <= kBucketBytes)) {
      bytes += static_cast<int64_t>(tensors[end].nbytes());
      ++end;
    }
    std::vector<torch::Tensor> flat;
    for (size_t i = begin; i < end; ++i) flat.push_back(tensors[i].reshape({-1}));
    torch::Tensor bucket = torch::cat(flat);
    SumInPlace(bucket);
    int64_t offset = 0;
    for (size_t i = begin; i < end; ++i) {
      const int64_t n = tensors[i].numel();
      tensors[i].copy_(bucket.narrow(0, offset, n).view(tensors[i].sizes()));
      offset += n;
    }
    begin = end;
  }
}

void ProcessGroup::Broadcast(torch::Tensor& tensor) {
  TORCH_CHECK(tensor.is_contiguous(), "ProcessGroup::Broadcast needs a contiguous tensor");
  Wait("a broadcast", [&] {
    std::vector<at::Tensor> t{tensor};
    impl_->gloo->broadcast(t)->wait();
  });
}

void ProcessGroup::BroadcastBytes(std::string* bytes) {
  torch::Tensor size = torch::full({1}, static_cast<int64_t>(bytes->size()), torch::kInt64);
  Broadcast(size);
  torch::Tensor data = torch::empty({size.item<int64_t>()}, torch::kUInt8);
  if (rank() == 0) std::memcpy(data.data_ptr(), bytes->data(), bytes->size());
  Broadcast(data);
  bytes->assign(static_cast<const char*>(data.data_ptr()), static_cast<size_t>(data.numel()));
}

c10::intrusive_ptr<net::CrossProcessSum> ProcessGroup::BatchNormSum() {
  return c10::make_intrusive<GroupSum>(this);
}

}  // namespace devo::train
