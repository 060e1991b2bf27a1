// MaxPool3x3Stride2 (inference_ops.h): oneDNN's max pooling for inference, which writes no
// indices (LibTorch's CPU max_pool2d computes them along: 0.64 ms against 0.11 ms for the
// R18 stem's 64 x 96 x 320 at 640x192, 2 threads).
#include <oneapi/dnnl/dnnl.hpp>

#include <array>
#include <map>
#include <mutex>

#include "core/net/inference_ops.h"
#include "core/net/onednn_engine.h"

namespace devo::net {

torch::Tensor MaxPool3x3Stride2(const torch::Tensor& x) {
  if (!FusedInferencePath(x)) return torch::max_pool2d(x, 3, 2, 1);
  using dnnl::memory;
  const int64_t b = x.size(0), c = x.size(1), h = x.size(2), w = x.size(3);
  const int64_t ho = (h - 1) / 2 + 1, wo = (w - 1) / 2 + 1;  // floor((n + 2 - 3) / 2) + 1
  const memory::desc src({b, c, h, w}, memory::data_type::f32, memory::format_tag::nhwc);
  const memory::desc dst({b, c, ho, wo}, memory::data_type::f32, memory::format_tag::nhwc);
  // One primitive a shape (a model sees one or two), made once.
  static std::mutex mutex;
  static std::map<std::array<int64_t, 4>, dnnl::pooling_v2_forward> primitives;
  dnnl::pooling_v2_forward pool;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    auto it = primitives.find({b, c, h, w});
    if (it == primitives.end()) {
      const dnnl::pooling_v2_forward::desc desc(dnnl::prop_kind::forward_inference,
                                                dnnl::algorithm::pooling_max, src, dst, {2, 2},
                                                {3, 3}, {0, 0}, {1, 1}, {1, 1});
      it = primitives
               .emplace(std::array<int64_t, 4>{b, c, h, w},
                        dnnl::pooling_v2_forward(
                            dnnl::pooling_v2_forward::primitive_desc(desc, OnednnEngine())))
               .first;
    }
    pool = it->second;
  }
  torch::Tensor out =
      torch::empty({b, c, ho, wo}, x.options().memory_format(torch::MemoryFormat::ChannelsLast));
  dnnl::engine& engine = OnednnEngine();
  dnnl::stream stream(engine);
  pool.execute(stream, {{DNNL_ARG_SRC, memory(src, engine, x.data_ptr<float>())},
                        {DNNL_ARG_DST, memory(dst, engine, out.data_ptr<float>())}});
  stream.wait();
  return out;
}

}  // namespace devo::net
