// The packed oneDNN inference convolution against LibTorch's conv2d and activations.
#include "core/net/packed_conv.h"

#include <gtest/gtest.h>

#include <vector>

namespace devo::net {
namespace {

constexpr auto kNhwc = torch::MemoryFormat::ChannelsLast;

torch::Tensor Reference(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b,
                        int64_t stride, int64_t padding, ConvActivation a,
                        const torch::Tensor& residual) {
  torch::Tensor y = torch::conv2d(x.contiguous(), w, b, stride, padding);
  if (residual.defined()) y = y + residual;
  switch (a) {
    case ConvActivation::kNone:
      return y;
    case ConvActivation::kRelu:
      return torch::relu(y);
    case ConvActivation::kElu:
      return torch::elu(y);
    case ConvActivation::kReluPlusEpsilon:
      return torch::relu(y) + 1e-8;
  }
  return y;
}

struct Case {
  int64_t batch, in, out, h, w, kernel, stride, padding;
};

TEST(PackedConv, EqualsConv2dWithActivationAndResidual) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(11);
  // The shapes devo runs: 3x3 / 1 (blocks, decoder), 3x3 / 2 and 1x1 / 2 (downsampling), the
  // stem's 7x7 / 2, and a padded decoder input (padding 0), with batches of one and two.
  const std::vector<Case> cases = {{1, 5, 7, 9, 11, 3, 1, 1},
                                   {2, 16, 8, 12, 10, 3, 2, 1},
                                   {1, 16, 32, 12, 10, 1, 2, 0},
                                   {1, 3, 64, 20, 24, 7, 2, 3},
                                   {2, 24, 16, 14, 18, 3, 1, 0}};
  for (const Case& c : cases) {
    const torch::Tensor x = torch::randn({c.batch, c.in, c.h, c.w}).contiguous(kNhwc);
    const torch::Tensor w = torch::randn({c.out, c.in, c.kernel, c.kernel}) * 0.2;
    const torch::Tensor b = torch::randn({c.out});
    const int64_t ho = (c.h + 2 * c.padding - c.kernel) / c.stride + 1;
    const int64_t wo = (c.w + 2 * c.padding - c.kernel) / c.stride + 1;
    const torch::Tensor residual = torch::randn({c.batch, c.out, ho, wo}).contiguous(kNhwc);
    for (const auto a : {ConvActivation::kNone, ConvActivation::kRelu, ConvActivation::kElu,
                         ConvActivation::kReluPlusEpsilon}) {
      for (const bool with_residual : {false, true}) {
        for (const bool with_bias : {true, false}) {
          SCOPED_TRACE(::testing::Message()
                       << "in " << c.in << " kernel " << c.kernel << " stride " << c.stride
                       << " activation " << static_cast<int>(a) << " residual " << with_residual
                       << " bias " << with_bias);
          PackedConv packed;
          const torch::Tensor r = with_residual ? residual : torch::Tensor();
          const torch::Tensor bias = with_bias ? b : torch::Tensor();
          const torch::Tensor got = packed.Run(x, w, bias, c.stride, c.padding, a, r);
          const torch::Tensor want = Reference(x, w, bias, c.stride, c.padding, a, r);
          ASSERT_EQ(got.sizes(), want.sizes());
          EXPECT_TRUE(got.is_contiguous(kNhwc));
          EXPECT_LT((got - want).abs().max().item<double>(), 2e-5);
          if (a == ConvActivation::kReluPlusEpsilon) {
            EXPECT_GE(got.min().item<float>(), 1e-8f);
          }
          // The same call again (packed weights reused) gives the same bits.
          EXPECT_TRUE(torch::equal(packed.Run(x, w, bias, c.stride, c.padding, a, r), got));
        }
      }
    }
  }
}

TEST(PackedConv, RepacksWhenTheWeightOrTheInputChanges) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(12);
  PackedConv packed;
  const torch::Tensor x = torch::randn({1, 8, 10, 12}).contiguous(kNhwc);
  torch::Tensor w = torch::randn({4, 8, 3, 3});
  const torch::Tensor b = torch::randn({4});
  const auto run = [&](const torch::Tensor& in, const torch::Tensor& weight) {
    return packed.Run(in, weight, b, 1, 1, ConvActivation::kNone);
  };
  const auto near = [](const torch::Tensor& a, const torch::Tensor& c) {
    return (a - c).abs().max().item<double>() < 2e-5;
  };
  EXPECT_TRUE(near(run(x, w), torch::conv2d(x, w, b, 1, 1)));
  // Changed in place (as FoldBatchNorm and weight loading do): the packed copy is stale.
  w.mul_(-2.0);
  EXPECT_TRUE(near(run(x, w), torch::conv2d(x, w, b, 1, 1)));
  // Another tensor.
  const torch::Tensor w2 = torch::randn({4, 8, 3, 3});
  EXPECT_TRUE(near(run(x, w2), torch::conv2d(x, w2, b, 1, 1)));
  // Another input size and batch.
  const torch::Tensor x2 = torch::randn({2, 8, 7, 5}).contiguous(kNhwc);
  EXPECT_TRUE(near(run(x2, w2), torch::conv2d(x2, w2, b, 1, 1)));
  // A copy of the module's conv starts unpacked and still computes the same.
  PackedConv copy = packed;
  EXPECT_TRUE(near(copy.Run(x, w2, b, 1, 1, ConvActivation::kNone), torch::conv2d(x, w2, b, 1, 1)));
}

TEST(PackedConv, TakesOnlyChannelsLastFloatsWithoutAutograd) {
  const torch::Tensor x = torch::randn({1, 4, 6, 6}).contiguous(kNhwc);
  EXPECT_FALSE(PackedConv::Usable(x));  // autograd on
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(PackedConv::Usable(x));
  EXPECT_FALSE(PackedConv::Usable(torch::randn({1, 4, 6, 6})));  // NCHW
  EXPECT_FALSE(PackedConv::Usable(x, torch::randn({1, 4, 6, 6})));
  PackedConv packed;
  EXPECT_THROW(packed.Run(torch::randn({1, 4, 6, 6}), torch::randn({2, 4, 3, 3}), {}, 1, 1,
                          ConvActivation::kNone),
               c10::Error);
  EXPECT_THROW(packed.Run(x, torch::randn({2, 5, 3, 3}), {}, 1, 1, ConvActivation::kNone),
               c10::Error);  // channels differ
  EXPECT_THROW(
      packed.Run(x, torch::randn({2, 4, 3, 3}), torch::randn({3}), 1, 1, ConvActivation::kNone),
      c10::Error);  // bias size
}

}  // namespace
}  // namespace devo::net
