// The Gloo process group of data-parallel training (core/train/process_group.h), over
// 127.0.0.1 only: two ranks as two threads of this process, each with its own group.
#include "core/train/process_group.h"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <future>
#include <thread>

#include "core/common/error.h"
#include "core/net/devnet.h"
#include "core/train/objective.h"
#include "tests/support/free_port.h"

namespace devo::train {
namespace {

int FreePort() { return testing::FreeLoopbackPort(); }

DistributedOptions Options(int rank, int port, double timeout_s) {
  DistributedOptions o;
  o.rank = rank;
  o.world_size = 2;
  o.master_addr = "127.0.0.1";
  o.master_port = port;
  o.timeout_s = timeout_s;
  return o;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

TEST(ProcessGroup, SumsBroadcastsAndSharesBytesOverLoopback) {
  const int port = FreePort();
  auto rank_work = [port](int rank) {
    ProcessGroup group(Options(rank, port, 30));
    EXPECT_EQ(group.rank(), rank);
    EXPECT_EQ(group.size(), 2);
    torch::Tensor t = torch::full({5}, static_cast<double>(rank + 1), torch::kFloat64);
    group.SumInPlace(t);
    EXPECT_TRUE(torch::equal(t, torch::full({5}, 3.0, torch::kFloat64)));
    // Many tensors of several shapes, more than one 32 MB bucket (9M floats).
    std::vector<torch::Tensor> many{torch::full({3, 4}, 1.0f * (rank + 1)),
                                    torch::full({9'000'000}, 0.5f * (rank + 1)),
                                    torch::arange(7, torch::kFloat32) * (rank + 1)};
    group.SumInPlace(many);
    EXPECT_TRUE(torch::equal(many[0], torch::full({3, 4}, 3.0f)));
    EXPECT_EQ(many[1].min().item<float>(), 1.5f);
    EXPECT_EQ(many[1].max().item<float>(), 1.5f);
    EXPECT_TRUE(torch::equal(many[2], torch::arange(7, torch::kFloat32) * 3));
    torch::Tensor b = torch::full({2, 2}, static_cast<int64_t>(10 + rank), torch::kInt64);
    group.Broadcast(b);
    EXPECT_TRUE(torch::equal(b, torch::full({2, 2}, int64_t{10}, torch::kInt64)));
    std::string bytes = rank == 0 ? std::string("rank 0's \0bytes", 15) : "other";
    group.BroadcastBytes(&bytes);
    EXPECT_EQ(bytes, std::string("rank 0's \0bytes", 15));
    EXPECT_FALSE(group.broken());
  };
  auto other = std::async(std::launch::async, rank_work, 1);
  rank_work(0);
  other.get();
}

TEST(ProcessGroup, APeerThatLeavesMakesTheNextCollectiveAPeerError) {
  const int port = FreePort();
  std::promise<void> left;
  auto other = std::async(std::launch::async, [&] {
    {
      ProcessGroup group(Options(1, port, 30));
      torch::Tensor t = torch::ones({1});
      group.SumInPlace(t);
    }  // rank 1 leaves: its sockets close
    left.set_value();
  });
  ProcessGroup group(Options(0, port, 30));
  torch::Tensor t = torch::ones({1});
  group.SumInPlace(t);
  left.get_future().wait();
  other.get();
  const auto start = std::chrono::steady_clock::now();
  try {
    group.SumInPlace(t);
    FAIL() << "a sum with a peer that left succeeded";
  } catch (const PeerError& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0 of 2: the training group broke"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(Seconds(start), 10.0);  // a closed connection is seen at once, not at the timeout
  EXPECT_TRUE(group.broken());
  EXPECT_THROW(group.SumInPlace(t), PeerError);  // and every later collective fails at once
}

TEST(ProcessGroup, APeerThatHangsIsAPeerErrorAtTheTimeout) {
  const int port = FreePort();
  std::promise<void> release;
  auto other = std::async(std::launch::async, [&] {
    ProcessGroup group(Options(1, port, 30));
    release.get_future().wait();  // joins, then never takes part in a collective
  });
  ProcessGroup group(Options(0, port, 1.5));
  torch::Tensor t = torch::ones({1});
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(group.SumInPlace(t), PeerError);
  const double waited = Seconds(start);
  EXPECT_GE(waited, 1.0);
  EXPECT_LT(waited, 10.0);
  release.set_value();
  other.get();
}

TEST(ProcessGroup, AGroupThatNeverFormsIsAPeerErrorNamingTheAddress) {
  const int port = FreePort();
  const auto start = std::chrono::steady_clock::now();
  try {
    ProcessGroup group(Options(1, port, 1.5));  // no rank 0 ever starts
    FAIL() << "joined a group without rank 0";
  } catch (const PeerError& e) {
    EXPECT_NE(std::string(e.what()).find("did not form at 127.0.0.1:" + std::to_string(port)),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(Seconds(start), 30.0);
  EXPECT_THROW(ProcessGroup(Options(2, port, 1)), ConfigError);  // rank 2 of 2
}

}  // namespace
}  // namespace devo::train

namespace devo::train {
namespace {

// The data-parallel step against one process on the whole batch, in double precision so that
// only exact arithmetic agrees: two ranks (threads) with their shards of a batch of 4, BatchNorm
// synchronised, L_d normalised over both, gradients summed; against the full batch's loss and
// gradients in one model. Every loss term on.
TEST(DataParallelStep, TwoShardsGiveTheWholeBatchsLossAndGradientsInDoublePrecision) {
  torch::set_num_threads(1);
  net::DevNetConfig c;
  c.height = 64;
  c.width = 96;
  c.planes = 8;
  c.min_depth_m = 1.0;
  c.softplus_density = true;
  auto make_model = [&] {
    torch::manual_seed(11);
    net::DevNet m(c);
    m->to(torch::kFloat64);
    m->train();
    return m;
  };
  const int64_t b = 4;
  torch::manual_seed(12);
  Batch batch;
  // Smooth random images (the photometric loss needs texture that warping can match).
  batch.colour =
      torch::nn::functional::interpolate(torch::rand({b * 3, 3, 16, 24}, torch::kFloat64),
                                         torch::nn::functional::InterpolateFuncOptions()
                                             .size(std::vector<int64_t>{c.height, c.width})
                                             .mode(torch::kBilinear)
                                             .align_corners(false))
          .view({b, 3, 3, c.height, c.width});
  batch.colour_aug = batch.colour.clone();
  batch.k = torch::tensor({0.58 * c.width, 0.0, 0.5 * c.width - 0.5, 0.0, 1.92 * c.height,
                           0.5 * c.height - 0.5, 0.0, 0.0, 1.0},
                          torch::kFloat64)
                .view({1, 3, 3})
                .repeat({b, 1, 1});
  auto gen = at::detail::createCPUGenerator(13);
  net::Planes planes = net::MakePlanes(b, c.plane_options(), true, gen);
  planes.depth = planes.depth.to(torch::kFloat64);
  planes.disparity = planes.disparity.to(torch::kFloat64);
  const TrainLossOptions options;  // every term on

  net::DevNet whole = make_model();
  const LossTerms reference = ComputeLoss(whole, batch, planes, options);
  reference.total.backward();

  std::array<net::DevNet, 2> models{make_model(), make_model()};
  std::array<double, 2> totals{};
  const int port = FreePort();
  auto rank_work = [&](int rank) {
    ProcessGroup group(Options(rank, port, 60));
    net::DevNet& m = models[static_cast<size_t>(rank)];
    EXPECT_EQ(net::SetCrossProcessSum(*m, group.BatchNormSum()), 2 * 20);  // two ResNet-18s
    const auto slice = [&](const torch::Tensor& t) { return t.narrow(0, int64_t{rank} * 2, 2); };
    Batch shard_batch{slice(batch.colour), slice(batch.colour_aug), slice(batch.k), {}, {}};
    const net::Planes shard_planes{slice(planes.depth), slice(planes.disparity)};
    BatchShard shard;
    shard.fraction = 0.5;
    shard.sum_over_ranks = [&](const torch::Tensor& t) { return group.Sum(t); };
    const LossTerms terms = ComputeLoss(m, shard_batch, shard_planes, options, &shard);
    totals[static_cast<size_t>(rank)] = group.Sum(terms.total * 0.5).item<double>();
    (terms.total * 0.5).backward();
    group.SumGradients(*m);
  };
  auto other = std::async(std::launch::async, rank_work, 1);
  rank_work(0);
  other.get();

  const double loss = reference.total.item<double>();
  EXPECT_NEAR(totals[0], loss, 1e-12 * loss);
  EXPECT_EQ(totals[0], totals[1]);
  const auto ref_params = whole->named_parameters();
  size_t compared = 0;
  double worst = 0;
  std::string worst_name;
  for (int r = 0; r < 2; ++r) {
    for (const auto& p : models[static_cast<size_t>(r)]->named_parameters()) {
      const torch::Tensor& g_ref = ref_params[p.key()].grad();
      if (!g_ref.defined()) {
        EXPECT_FALSE(p.value().grad().defined()) << p.key();
        continue;
      }
      const double scale = std::max(g_ref.abs().max().item<double>(), 1e-300);
      const double d = (p.value().grad() - g_ref).abs().max().item<double>() / scale;
      if (d > worst) {
        worst = d;
        worst_name = p.key();
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 200u);
  EXPECT_LT(worst, 1e-9) << worst_name;
  // The running statistics every rank keeps are the whole batch's.
  const auto ref_buffers = whole->named_buffers();
  for (const auto& p : models[1]->named_buffers()) {
    if (!p.value().is_floating_point()) continue;
    EXPECT_LT((p.value() - ref_buffers[p.key()]).abs().max().item<double>(), 1e-10) << p.key();
  }
}

}  // namespace
}  // namespace devo::train
