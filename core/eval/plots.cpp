#include "core/eval/plots.h"

#include <fmt/format.h>
#include <plplot/plstream.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/common/atomic_file.h"
#include "core/common/error.h"

namespace devo {
namespace fs = std::filesystem;
namespace {

constexpr int kBlack = 1, kRed = 2, kBlue = 3, kGrey = 4;

// One PNG page: white background, black axes, red and blue data colours.
std::unique_ptr<plstream> OpenPage(const fs::path& file, int width_px, int height_px) {
  auto pls = std::make_unique<plstream>();
  pls->sdev("pngcairo");
  pls->sfnam(file.c_str());
  pls->spage(0.0, 0.0, width_px, height_px, 0, 0);
  pls->scolbg(255, 255, 255);
  pls->scol0(kBlack, 0, 0, 0);
  pls->scol0(kRed, 220, 30, 30);
  pls->scol0(kBlue, 30, 70, 200);
  pls->scol0(kGrey, 150, 150, 150);
  pls->init();
  pls->schr(0.0, 1.1);
  return pls;
}

struct Range {
  double lo, hi;
};

Range PaddedRange(const std::vector<double>& a, const std::vector<double>& b, double pad_frac) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* v : {&a, &b}) {
    for (const double x : *v) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  if (!(hi > lo)) {
    lo -= 1.0;
    hi += 1.0;
  }
  const double pad = (hi - lo) * pad_frac;
  return {lo - pad, hi + pad};
}

void Legend(plstream& pls, const std::vector<std::string>& labels,
            const std::vector<PLINT>& colours) {
  const PLINT n = static_cast<PLINT>(labels.size());
  std::vector<PLINT> opts(labels.size(), PL_LEGEND_LINE);
  std::vector<const char*> text;
  text.reserve(labels.size());
  for (const auto& l : labels) text.push_back(l.c_str());
  std::vector<PLINT> styles(labels.size(), 1);
  std::vector<PLFLT> widths(labels.size(), 2.0);
  PLFLT w = 0, h = 0;
  pls.legend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE, 0.02, 0.02, 0.1, 0, kBlack, 1,
             0, 0, n, opts.data(), 1.0, 1.0, 2.0, 0.0, colours.data(), text.data(), nullptr,
             nullptr, nullptr, nullptr, colours.data(), styles.data(), widths.data(), nullptr,
             nullptr, nullptr, nullptr);
}

fs::path PathPlot(const fs::path& dir, const SequenceEvaluation& e) {
  std::vector<double> gx, gz, ex, ez;
  for (const Pose& p : e.gt_matched) {
    gx.push_back(p(0, 3));
    gz.push_back(p(2, 3));
  }
  for (const Pose& p : e.est_aligned) {
    ex.push_back(p(0, 3));
    ez.push_back(p(2, 3));
  }
  // Square extent so the path keeps its true shape.
  const Range rx = PaddedRange(gx, ex, 0.05), rz = PaddedRange(gz, ez, 0.05);
  const double half = 0.5 * std::max(rx.hi - rx.lo, rz.hi - rz.lo);
  const double cx = 0.5 * (rx.lo + rx.hi), cz = 0.5 * (rz.lo + rz.hi);

  fs::path file = dir / (e.name + "_path.png");
  WriteThroughTemporary(file, [&](const fs::path& tmp) {
    auto pls = OpenPage(tmp, 800, 800);
    pls->col0(kBlack);
    pls->env(cx - half, cx + half, cz - half, cz + half, 1, 0);
    pls->lab("x [m]", "z [m]",
             fmt::format("{}: path (alignment {})", e.name, ToString(e.align_mode)).c_str());
    pls->width(2.0);
    pls->col0(kRed);
    pls->line(static_cast<PLINT>(gx.size()), gx.data(), gz.data());
    pls->col0(kBlue);
    pls->line(static_cast<PLINT>(ex.size()), ex.data(), ez.data());
    pls->col0(kBlack);
    PLFLT sx = gx.front(), sz = gz.front();
    pls->poin(1, &sx, &sz, 17);
    pls->width(1.0);
    Legend(*pls,
           {
               "Ground truth",
               "Estimate",
           },
           {kRed, kBlue});
  });
  return file;
}

fs::path BinPlot(const fs::path& file, const std::string& title, const std::string& xlabel,
                 const std::string& ylabel, const std::vector<double>& x,
                 const std::vector<double>& y) {
  WriteThroughTemporary(file, [&](const fs::path& tmp) {
    auto pls = OpenPage(tmp, 800, 500);
    const Range rx = PaddedRange(x, {}, 0.05);
    double ymax = *std::max_element(y.begin(), y.end());
    if (!(ymax > 0.0)) ymax = 1.0;
    pls->col0(kBlack);
    pls->env(rx.lo, rx.hi, 0.0, ymax * 1.15, 0, 2);
    pls->lab(xlabel.c_str(), ylabel.c_str(), title.c_str());
    pls->width(2.0);
    pls->col0(kBlue);
    pls->line(static_cast<PLINT>(x.size()), x.data(), y.data());
    pls->poin(static_cast<PLINT>(x.size()), x.data(), y.data(), 9);
  });
  return file;
}

}  // namespace

std::vector<fs::path> WriteKittiBinPlots(const fs::path& dir, const std::string& name,
                                         const KittiSummary& s) {
  std::vector<fs::path> files;
  if (!s.per_length.empty()) {
    std::vector<double> len, t, r;
    for (const auto& b : s.per_length) {
      len.push_back(b.key);
      t.push_back(b.t_err_percent);
      r.push_back(b.r_err_deg_per_100m);
    }
    files.push_back(BinPlot(dir / (name + "_tl.png"), name + ": translation error",
                            "Path length [m]", "Translation error [%]", len, t));
    files.push_back(BinPlot(dir / (name + "_rl.png"), name + ": rotation error", "Path length [m]",
                            "Rotation error [deg/100m]", len, r));
  }
  if (!s.per_speed.empty()) {
    std::vector<double> v, t, r;
    for (const auto& b : s.per_speed) {
      v.push_back(b.key * 3.6);
      t.push_back(b.t_err_percent);
      r.push_back(b.r_err_deg_per_100m);
    }
    files.push_back(BinPlot(dir / (name + "_tv.png"), name + ": translation error", "Speed [km/h]",
                            "Translation error [%]", v, t));
    files.push_back(BinPlot(dir / (name + "_rv.png"), name + ": rotation error", "Speed [km/h]",
                            "Rotation error [deg/100m]", v, r));
  }
  return files;
}

std::vector<fs::path> WriteEvaluationPlots(const fs::path& dir, const SequenceEvaluation& e) {
  DEVO_CHECK(!e.gt_matched.empty(), "nothing to plot");
  std::vector<fs::path> files{PathPlot(dir, e)};
  const auto bins = WriteKittiBinPlots(dir, e.name, e.kitti);
  files.insert(files.end(), bins.begin(), bins.end());
  return files;
}

}  // namespace devo
