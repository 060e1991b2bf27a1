#include "core/eval/depth_metrics.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/common/error.h"

namespace devo {

DepthErrors ComputeDepthErrors(const cv::Mat& gt_m, const cv::Mat& pred_m,
                               const DepthEvalOptions& o) {
  DEVO_CHECK(gt_m.type() == CV_32FC1 && pred_m.type() == CV_32FC1, "depth maps must be CV_32F");
  DEVO_CHECK(gt_m.size() == pred_m.size(), "depth maps must have one size");
  const int h = gt_m.rows, w = gt_m.cols;
  int r0 = 0, r1 = h, c0 = 0, c1 = w;
  if (o.garg_crop) {
    // Monodepth2 truncates the fractions to integers.
    r0 = static_cast<int>(0.40810811 * h);
    r1 = static_cast<int>(0.99189189 * h);
    c0 = static_cast<int>(0.03594771 * w);
    c1 = static_cast<int>(0.96405229 * w);
  }
  std::vector<double> g, p;
  for (int y = r0; y < r1; ++y) {
    const float* gr = gt_m.ptr<float>(y);
    const float* pr = pred_m.ptr<float>(y);
    for (int x = c0; x < c1; ++x) {
      if (gr[x] > o.min_depth_m && gr[x] < o.max_depth_m && std::isfinite(pr[x])) {
        g.push_back(gr[x]);
        p.push_back(pr[x]);
      }
    }
  }
  DepthErrors e;
  if (g.empty()) return e;
  {
    auto median = [](std::vector<double> v) {
      // numpy's median: the mean of the two middle values for an even count.
      const size_t n = v.size();
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
      double m = v[n / 2];
      if (n % 2 == 0) {
        m = (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2))) / 2;
      }
      return m;
    };
    const double mp = median(p);
    e.median_scale = mp > 0 ? median(g) / mp : 1.0;
    if (o.median_scaling) {
      for (double& v : p) v *= e.median_scale;
    }
  }
  double sum_abs = 0, sum_sq = 0, sum_se = 0, sum_le = 0;
  long long n1 = 0, n2 = 0, n3 = 0;
  for (size_t i = 0; i < g.size(); ++i) {
    const double gi = g[i];
    const double pi = std::clamp(p[i], o.min_depth_m, o.max_depth_m);
    const double thresh = std::max(gi / pi, pi / gi);
    n1 += thresh < 1.25;
    n2 += thresh < 1.25 * 1.25;
    n3 += thresh < 1.25 * 1.25 * 1.25;
    sum_abs += std::abs(gi - pi) / gi;
    sum_sq += (gi - pi) * (gi - pi) / gi;
    sum_se += (gi - pi) * (gi - pi);
    const double le = std::log(gi) - std::log(pi);
    sum_le += le * le;
  }
  const auto n = static_cast<double>(g.size());
  e.abs_rel = sum_abs / n;
  e.sq_rel = sum_sq / n;
  e.rmse = std::sqrt(sum_se / n);
  e.rmse_log = std::sqrt(sum_le / n);
  e.a1 = static_cast<double>(n1) / n;
  e.a2 = static_cast<double>(n2) / n;
  e.a3 = static_cast<double>(n3) / n;
  e.images = 1;
  e.pixels = static_cast<long long>(g.size());
  return e;
}

DepthErrors PoolDepthErrors(const std::vector<DepthErrors>& per_image) {
  DepthErrors out;
  out.median_scale = 0;
  std::vector<double> scales;
  for (const auto& e : per_image) {
    if (e.images == 0) continue;
    out.abs_rel += e.abs_rel;
    out.sq_rel += e.sq_rel;
    out.rmse += e.rmse;
    out.rmse_log += e.rmse_log;
    out.a1 += e.a1;
    out.a2 += e.a2;
    out.a3 += e.a3;
    out.pixels += e.pixels;
    scales.push_back(e.median_scale);
    ++out.images;
  }
  if (out.images == 0) throw DataError("no image had a valid ground-truth pixel");
  const auto n = static_cast<double>(out.images);
  out.abs_rel /= n;
  out.sq_rel /= n;
  out.rmse /= n;
  out.rmse_log /= n;
  out.a1 /= n;
  out.a2 /= n;
  out.a3 /= n;
  for (double s : scales) out.median_scale += s / n;
  for (double s : scales)
    out.median_scale_std += (s - out.median_scale) * (s - out.median_scale) / n;
  out.median_scale_std = std::sqrt(out.median_scale_std);
  return out;
}

std::string FormatDepthErrors(const DepthErrors& e) {
  return fmt::format(
      "{:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n{:8.3f} {:8.3f} {:8.3f} {:8.3f} {:8.3f} {:8.3f} "
      "{:8.3f}\n({} images, {} pixels, median scale {:.3f} +- {:.3f})\n",
      "abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3", e.abs_rel, e.sq_rel, e.rmse,
      e.rmse_log, e.a1, e.a2, e.a3, e.images, e.pixels, e.median_scale, e.median_scale_std);
}

}  // namespace devo
