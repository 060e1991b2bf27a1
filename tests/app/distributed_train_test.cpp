// Data-parallel `devo train` as users run it: several devo processes on this machine, over
// 127.0.0.1 only. Two ranks of batch 2 against one process of batch 4 on the same seed, a
// two-rank resume against an uninterrupted two-rank run, and a rank that dies or hangs.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "core/net/checkpoint.h"
#include "tests/support/devo_cli.h"
#include "tests/support/devo_process.h"
#include "tests/support/free_port.h"
#include "tests/support/temp_dir.h"
#include "tests/support/train_log.h"

namespace devo {
namespace {
namespace fs = std::filesystem;
using testing::DevoProcess;
using testing::Slurp;
using testing::TrainLosses;

class DistributedTrain : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(testing::RunDevo("synth --out " + (dir_ / "data").string() +
                               " --frames 10 --seed 4 --width 96 --height 64 --supersample 1")
                  .code,
              0);
  }
  void WriteConfig(int steps, int checkpoint_every) {
    std::ofstream(dir_ / "train.yaml")
        << "model:\n  height: 64\n  width: 96\n  planes: 8\n  min_depth_m: 1.0\n"
           "  softplus_density: true\noptim:\n  batch_size: 4\n  max_steps: "
        << steps << "\n  checkpoint_every: " << checkpoint_every << "\n  prefetch: 1\n";
  }
  std::vector<std::string> Train(const std::string& out) const {
    return {"train",
            "--data",
            (dir_ / "data").string(),
            "--split",
            "odometry",
            "--config",
            (dir_ / "train.yaml").string(),
            "--out",
            (dir_ / out).string(),
            "--threads",
            "1"};
  }
  static std::vector<std::string> Rank(std::vector<std::string> args, int rank, int port,
                                       double timeout_s) {
    for (const std::string& a :
         {std::string("--world-size"), std::string("2"), std::string("--rank"),
          std::to_string(rank), std::string("--master-addr"), std::string("127.0.0.1"),
          std::string("--master-port"), std::to_string(port), std::string("--dist-timeout"),
          std::to_string(timeout_s)}) {
      args.push_back(a);
    }
    return args;
  }
  // Runs two ranks of `args` to the end; returns their exit codes.
  std::pair<int, int> RunPair(const std::vector<std::string>& args, const std::string& tag) {
    const int port = testing::FreeLoopbackPort();
    DevoProcess r0(Rank(args, 0, port, 120), dir_ / (tag + "_rank0.log"));
    DevoProcess r1(Rank(args, 1, port, 120), dir_ / (tag + "_rank1.log"));
    EXPECT_TRUE(r0.Wait(280)) << "rank 0 still running";
    EXPECT_TRUE(r1.Wait(20)) << "rank 1 still running";
    return {r0.code(), r1.code()};
  }
  std::string Log(const std::string& name) const { return Slurp(dir_ / name); }

  testing::TempDir dir_;
};

TEST_F(DistributedTrain, TwoRanksOfTwoEqualOneProcessOfFourAndResumeIsExact) {
  WriteConfig(4, 2);
  ASSERT_EQ(testing::RunDevo([&] {
              std::string cmd;
              for (const auto& a : Train("single")) cmd += "'" + a + "' ";
              return cmd;
            }())
                .code,
            0);
  const auto [c0, c1] = RunPair(Train("pair"), "pair");
  ASSERT_EQ(c0, 0) << Log("pair_rank0.log");
  ASSERT_EQ(c1, 0) << Log("pair_rank1.log");
  EXPECT_NE(Log("pair_rank1.log").find("rank 1 of 2: trained 4 steps"), std::string::npos)
      << Log("pair_rank1.log");
  // Rank 1 wrote nothing of its own: one log, one model, from rank 0.
  const std::vector<double> single = TrainLosses(dir_ / "single" / "train_log.jsonl");
  const std::vector<double> pair = TrainLosses(dir_ / "pair" / "train_log.jsonl");
  ASSERT_EQ(single.size(), 4u);
  ASSERT_EQ(pair.size(), 4u);
  // Equal up to float summation order (BatchNorm statistics, L_d's normaliser and the gradients
  // are sums over the ranks; DataParallelStep shows the step exact to 1e-13 in double
  // precision). In float32 the first step's loss agrees to 3e-7 relative; Adam's first steps
  // move every weight by about lr whatever the gradient's size, so a near-zero gradient whose
  // sign rounding flips moves a weight the other way, and later losses drift apart: measured
  // 4e-5 relative by step 3 (one process on 1 or 2 threads alone: 3e-6).
  EXPECT_NEAR(pair[0], single[0], 1e-6 * std::abs(single[0]));
  for (size_t i = 1; i < single.size(); ++i) {
    EXPECT_NEAR(pair[i], single[i], 2e-4 * std::abs(single[i])) << "step " << i;
  }
  EXPECT_NE(pair[3], pair[0]);  // the steps did change the weights
  // The weights after 4 Adam steps, all parameters as one vector (and the float buffers, the
  // BatchNorm running statistics, as another): relative L2 difference measured 6.5e-4 (one
  // process on 1 or 2 threads: 8e-5).
  net::DevNet a = net::LoadModel(dir_ / "single" / "model");
  net::DevNet b = net::LoadModel(dir_ / "pair" / "model");
  auto flat = [](const std::vector<torch::Tensor>& ts) {
    std::vector<torch::Tensor> f;
    for (const auto& t : ts) {
      if (t.is_floating_point()) f.push_back(t.reshape({-1}).to(torch::kFloat64));
    }
    return torch::cat(f);
  };
  const torch::Tensor wa = flat(a->parameters()), wb = flat(b->parameters());
  EXPECT_LT(((wa - wb).norm() / wa.norm()).item<double>(), 5e-3);
  const torch::Tensor ba = flat(a->buffers()), bb = flat(b->buffers());
  EXPECT_LT(((ba - bb).norm() / ba.norm()).item<double>(), 5e-3);
  EXPECT_GT(wa.numel(), 20'000'000);  // both ResNet-18 encoders and the decoders

  // Resume: the group killed after its first checkpoint (rank 0 by SIGKILL; rank 1 finds its
  // peer gone and stops with exit code 3), then resumed, ends where the uninterrupted two-rank
  // run did, byte for byte.
  {
    const int port = testing::FreeLoopbackPort();
    DevoProcess r0(Rank(Train("killed"), 0, port, 60), dir_ / "killed_rank0.log");
    DevoProcess r1(Rank(Train("killed"), 1, port, 60), dir_ / "killed_rank1.log");
    ASSERT_TRUE(testing::WaitForFile(dir_ / "killed" / "checkpoints" / "latest", 240));
    r0.Signal(SIGKILL);
    ASSERT_TRUE(r0.Wait(20));
    ASSERT_TRUE(r1.Wait(60)) << "rank 1 still running after rank 0 was killed";
    EXPECT_EQ(r1.code(), 3) << Log("killed_rank1.log");
  }
  std::vector<std::string> resume = Train("killed");
  resume.push_back("--resume");
  const auto [k0, k1] = RunPair(resume, "resumed");
  ASSERT_EQ(k0, 0) << Log("resumed_rank0.log");
  ASSERT_EQ(k1, 0) << Log("resumed_rank1.log");
  EXPECT_EQ(TrainLosses(dir_ / "killed" / "train_log.jsonl"), pair);
  const bool same =
      Slurp(dir_ / "killed" / "model" / "model.pt") == Slurp(dir_ / "pair" / "model" / "model.pt");
  EXPECT_TRUE(same) << "final model.pt differs after a two-rank resume";
}

TEST_F(DistributedTrain, ARankThatDiesOrHangsStopsTheOtherWithinTheTimeout) {
  WriteConfig(60, 1);
  // Long enough that a busy machine (ctest -j2, sanitizers) never makes a healthy rank wait
  // this long for the other (rank 0 writes a checkpoint every step here).
  const double timeout_s = 15;
  {  // killed: the survivor sees the closed connection at its next collective
    const int port = testing::FreeLoopbackPort();
    DevoProcess r0(Rank(Train("died"), 0, port, timeout_s), dir_ / "died_rank0.log");
    DevoProcess r1(Rank(Train("died"), 1, port, timeout_s), dir_ / "died_rank1.log");
    ASSERT_TRUE(testing::WaitForFile(dir_ / "died" / "checkpoints" / "latest", 240));
    r1.Signal(SIGKILL);
    const auto start = std::chrono::steady_clock::now();
    ASSERT_TRUE(r0.Wait(timeout_s + 30)) << "rank 0 still running after rank 1 died";
    // (at once: a closed connection, not the timeout)
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
              timeout_s);
    EXPECT_EQ(r0.code(), 3) << Log("died_rank0.log");
    EXPECT_NE(Log("died_rank0.log").find("rank 0 of 2: the training group broke"),
              std::string::npos)
        << Log("died_rank0.log");
  }
  {  // hung (SIGSTOP): the survivor gives up after --dist-timeout
    const int port = testing::FreeLoopbackPort();
    DevoProcess r0(Rank(Train("hung"), 0, port, timeout_s), dir_ / "hung_rank0.log");
    DevoProcess r1(Rank(Train("hung"), 1, port, timeout_s), dir_ / "hung_rank1.log");
    ASSERT_TRUE(testing::WaitForFile(dir_ / "hung" / "checkpoints" / "latest", 240));
    r1.Signal(SIGSTOP);
    const auto start = std::chrono::steady_clock::now();
    ASSERT_TRUE(r0.Wait(timeout_s + 60)) << "rank 0 still running with rank 1 stopped";
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r0.code(), 3) << Log("hung_rank0.log");
    EXPECT_GE(waited, timeout_s - 1) << "gave up before the timeout: " << Log("hung_rank0.log");
    r1.Signal(SIGKILL);
  }
}

TEST_F(DistributedTrain, ASignalToOneRankStopsTheGroupAfterTheSameStepAndResumeFinishesIt) {
  WriteConfig(6, 2);
  const int port = testing::FreeLoopbackPort();
  {
    DevoProcess r0(Rank(Train("termed"), 0, port, 60), dir_ / "termed_rank0.log");
    DevoProcess r1(Rank(Train("termed"), 1, port, 60), dir_ / "termed_rank1.log");
    ASSERT_TRUE(testing::WaitForFile(dir_ / "termed" / "checkpoints" / "latest", 240));
    r1.Signal(SIGTERM);  // rank 1 only
    ASSERT_TRUE(r1.Wait(60));
    ASSERT_TRUE(r0.Wait(60));
    EXPECT_EQ(r1.code(), 143) << Log("termed_rank1.log");
    EXPECT_EQ(r0.code(), 143) << Log("termed_rank0.log");
    EXPECT_NE(Log("termed_rank0.log").find("another rank's signal"), std::string::npos)
        << Log("termed_rank0.log");
  }
  EXPECT_FALSE(fs::exists(dir_ / "termed" / "model" / "model.pt"));
  const size_t before = TrainLosses(dir_ / "termed" / "train_log.jsonl").size();
  EXPECT_GE(before, 2u);
  EXPECT_LT(before, 6u);
  std::vector<std::string> resume = Train("termed");
  resume.push_back("--resume");
  const auto [c0, c1] = RunPair(resume, "termed_resumed");
  EXPECT_EQ(c0, 0) << Log("termed_resumed_rank0.log");
  EXPECT_EQ(c1, 0) << Log("termed_resumed_rank1.log");
  EXPECT_EQ(TrainLosses(dir_ / "termed" / "train_log.jsonl").size(), 6u);
  EXPECT_TRUE(fs::exists(dir_ / "termed" / "model" / "model.pt"));
}

TEST_F(DistributedTrain, ARankThatCannotStartStopsTheGroupAtOnce) {
  WriteConfig(4, 2);
  const int port = testing::FreeLoopbackPort();
  std::vector<std::string> broken = Train("broken");
  broken[2] = (dir_ / "no_such_data").string();  // --data
  const auto start = std::chrono::steady_clock::now();
  DevoProcess r0(Rank(Train("broken"), 0, port, 120), dir_ / "broken_rank0.log");
  DevoProcess r1(Rank(broken, 1, port, 120), dir_ / "broken_rank1.log");
  ASSERT_TRUE(r1.Wait(60));
  ASSERT_TRUE(r0.Wait(60));
  // Well before the 120 s timeout: the ranks agree that one could not start.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60);
  EXPECT_EQ(r1.code(), 2) << Log("broken_rank1.log");
  EXPECT_NE(Log("broken_rank1.log").find("no_such_data"), std::string::npos)
      << Log("broken_rank1.log");
  EXPECT_EQ(r0.code(), 3) << Log("broken_rank0.log");
  EXPECT_NE(Log("broken_rank0.log").find("1 other rank(s) could not start"), std::string::npos)
      << Log("broken_rank0.log");
}

TEST_F(DistributedTrain, AGlobalBatchThatDoesNotSplitIsRefusedByEveryRank) {
  std::ofstream(dir_ / "train.yaml") << "model:\n  height: 64\n  width: 96\n  planes: 8\n"
                                        "optim:\n  batch_size: 3\n  max_steps: 1\n";
  const auto [c0, c1] = RunPair(Train("odd"), "odd");
  EXPECT_EQ(c0, 2) << Log("odd_rank0.log");
  EXPECT_EQ(c1, 2) << Log("odd_rank1.log");
  EXPECT_NE(Log("odd_rank0.log").find("cannot be split into 2 equal shards"), std::string::npos)
      << Log("odd_rank0.log");
}

}  // namespace
}  // namespace devo
