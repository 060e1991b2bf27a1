#include "core/net/weight_import.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <fstream>
#include <iterator>

#include "core/common/error.h"

namespace devo::net {
namespace fs = std::filesystem;
namespace {

c10::Dict<c10::IValue, c10::IValue> ReadTensorDict(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, 0, "cannot open for reading");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  c10::IValue value;
  try {
    value = torch::pickle_load(bytes);
  } catch (const c10::Error& e) {
    throw IoError(path, 0,
                  "cannot read (truncated, or an OrderedDict .pth not converted by "
                  "tools/convert_pth.py?): " +
                      std::string(e.what_without_backtrace()).substr(0, 160));
  }
  if (!value.isGenericDict()) throw IoError(path, 0, "not a dict of tensors");
  return value.toGenericDict();
}

// Copies `src` into `dst`: exactly when shapes agree, else into the leading part when every
// dimension of src fits (rest zeroed). Returns 0 exact, 1 partial, -1 not possible.
int CopyInto(torch::Tensor& dst, const torch::Tensor& src) {
  torch::NoGradGuard no_grad;
  if (dst.sizes() == src.sizes()) {
    dst.copy_(src);
    return 0;
  }
  if (dst.dim() != src.dim()) return -1;
  torch::Tensor view = dst;
  for (int64_t d = 0; d < src.dim(); ++d) {
    if (src.size(d) > dst.size(d)) return -1;
    view = view.narrow(d, 0, src.size(d));
  }
  dst.zero_();
  view.copy_(src);
  return 1;
}

// DevNet's released decoder key "<part><i>.<rest>" (stage i = 4..0) as devo's
// "<part>.<4 - i>.<rest>"; "" for any other key.
std::string ReleasedName(const std::string& key) {
  for (const char* part : {"reduce", "iconv", "merge", "disp"}) {
    const std::string p = part;
    if (key.size() > p.size() + 2 && key.compare(0, p.size(), p) == 0 && key[p.size()] >= '0' &&
        key[p.size()] <= '4' && key[p.size() + 1] == '.') {
      return fmt::format("{}.{}.{}", p, 4 - (key[p.size()] - '0'), key.substr(p.size() + 2));
    }
  }
  return "";
}

// Reverses the plane order of a released decoder's densities in `src` (devo's name `name`):
// the heads' outputs, and the 0.1 x sigma inputs of the next stage's iconv (the last `planes`
// input channels).
torch::Tensor ReversePlanes(const std::string& name, const torch::Tensor& src, int64_t planes) {
  const auto flip_tail = [&](const torch::Tensor& t, int64_t dim) {
    torch::Tensor out = t.clone();
    const int64_t n = t.size(dim);
    out.narrow(dim, n - planes, planes).copy_(t.narrow(dim, n - planes, planes).flip({dim}));
    return out;
  };
  if (name.rfind("disp.", 0) == 0) return src.flip({0});
  if (name.rfind("iconv.", 0) == 0 && name.rfind("iconv.0.", 0) != 0 &&
      name.find(".weight") != std::string::npos) {
    return flip_tail(src, 1);
  }
  return src;
}

}  // namespace

ImportReport ImportMonodepth2Weights(const fs::path& dir, DevNet& model, ReleasedPlaneOrder order) {
  if (!fs::is_directory(dir)) throw IoError(dir, 0, "weights folder not found");
  ImportReport report;
  auto params = model->named_parameters();
  auto buffers = model->named_buffers();
  const std::vector<std::pair<std::string, std::string>> files = {{"encoder", "depth_encoder."},
                                                                  {"depth", "depth_decoder."},
                                                                  {"pose_encoder", "pose_encoder."},
                                                                  {"pose", "pose_decoder."}};
  for (const auto& [file, prefix] : files) {
    const fs::path path = dir / (file + ".pt");
    if (!fs::exists(path)) continue;
    report.files.push_back(path.string());
    for (const auto& item : ReadTensorDict(path)) {
      const std::string key = item.key().toStringRef();
      if (!item.value().isTensor()) {
        report.skipped.push_back(fmt::format("{}:{} (not a tensor)", file, key));
        continue;
      }
      torch::Tensor src = item.value().toTensor().to(torch::kFloat32);
      const std::string released = file == "depth" ? ReleasedName(key) : "";
      const bool released_model = model->config().decoder == "released";
      if (!released.empty() && !released_model) {
        throw IoError(path, 0,
                      fmt::format("key '{}' is DevNet's released decoder: import it into a model "
                                  "with decoder 'released' (--decoder released)",
                                  key));
      }
      if (file == "depth" && released_model && released.empty()) {
        throw IoError(path, 0,
                      fmt::format("key '{}' is not DevNet's released decoder (reduce<i>, iconv<i>, "
                                  "merge<i>, disp<i>), which the model has",
                                  key));
      }
      if (!released.empty() && order == ReleasedPlaneOrder::kFarToNear) {
        src = ReversePlanes(released, src, model->config().planes);
      }
      const std::string name = prefix + (released.empty() ? key : released);
      torch::Tensor* dst = params.find(name);
      if (dst == nullptr) dst = buffers.find(name);
      if (dst == nullptr) {
        report.skipped.push_back(fmt::format("{}:{} (no parameter {})", file, key, name));
        continue;
      }
      const bool head =
          file == "depth" && (key.rfind("decoder.1", 0) == 0 && key.size() > 10 && key[9] != '.');
      if (head) {  // decoder.10-13: Monodepth2's 1-channel disparity heads
        report.skipped.push_back(fmt::format(
            "{}:{} (a 1-channel disparity head; devo's head has K density channels)", file, key));
        continue;
      }
      torch::Tensor source = src.to(dst->dtype());
      if (file == "pose" && key.rfind("net.3.", 0) == 0 && source.size(0) == 12) {
        source = source.narrow(0, 0, 6);  // frame 0's axis-angle and translation
      }
      const int how = CopyInto(*dst, source);
      if (how == 0) {
        report.copied.push_back(name);
      } else if (how == 1) {
        report.partial.push_back(name);
      } else {
        report.skipped.push_back(fmt::format("{}:{} (shape {} does not fit {})", file, key,
                                             fmt::join(src.sizes().vec(), "x"),
                                             fmt::join(dst->sizes().vec(), "x")));
      }
    }
  }
  if (report.files.empty()) {
    throw IoError(dir, 0,
                  "none of encoder.pt, depth.pt, pose_encoder.pt, pose.pt found (convert .pth "
                  "files with tools/convert_pth.py)");
  }
  return report;
}

}  // namespace devo::net
