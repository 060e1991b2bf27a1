#include "core/train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/progress.h"
#include "core/common/text_parse.h"
#include "core/config/config_reader.h"
#include "core/net/checkpoint.h"
#include "core/train/batch_loader.h"
#include "core/train/objective.h"

namespace devo::train {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

uint64_t StepSeed(uint64_t seed, int64_t step) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(step) + 0x1234567ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return (z ^ (z >> 31)) & 0x7FFFFFFFFFFFFFFFULL;
}

struct Checkpoint {
  fs::path dir;
  int64_t step = 0;
  int64_t bad_steps = 0;
};

std::optional<Checkpoint> FindLatest(const fs::path& out) {
  const fs::path pointer = out / "checkpoints" / "latest";
  if (!fs::exists(pointer)) return std::nullopt;
  std::string name = ReadTextFile(pointer);
  while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
  Checkpoint c;
  c.dir = out / "checkpoints" / name;
  const fs::path state = c.dir / "state.json";
  json j;
  try {
    j = json::parse(ReadTextFile(state));
    c.step = j.at("step").get<int64_t>();
    c.bad_steps = j.at("bad_steps").get<int64_t>();
  } catch (const json::exception& e) {
    throw IoError(state, 0, fmt::format("malformed checkpoint state: {}", e.what()));
  }
  return c;
}

void SaveCheckpoint(const fs::path& out, net::DevNet& model, torch::optim::Adam& optimizer,
                    const ModelSpec& spec, int64_t step, int64_t bad_steps) {
  const std::string name = fmt::format("step_{:08d}", step);
  const fs::path dir = out / "checkpoints" / name;
  const fs::path tmp = out / "checkpoints" / (name + ".partial");
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  ModelSpec s = spec;
  s.step = step;
  net::SaveModel(tmp, model, s);
  {
    std::ostringstream bytes;  // in memory: deterministic archive names (see checkpoint.cpp)
    torch::save(optimizer, bytes);
    WriteFileAtomically(tmp / "optimizer.pt", bytes.str());
  }
  WriteFileAtomically(tmp / "state.json",
                      json{{"step", step}, {"bad_steps", bad_steps}}.dump(2) + "\n");
  fs::remove_all(dir);
  fs::rename(tmp, dir);
  std::string previous;
  const fs::path pointer = out / "checkpoints" / "latest";
  if (fs::exists(pointer)) previous = ReadTextFile(pointer);
  WriteFileAtomically(pointer, name + "\n");
  while (!previous.empty() && previous.back() == '\n') previous.pop_back();
  if (!previous.empty() && previous != name) fs::remove_all(out / "checkpoints" / previous);
}

std::vector<std::string> LogLinesBefore(const fs::path& log, int64_t step) {
  std::vector<std::string> kept;
  if (!fs::exists(log)) return kept;
  std::istringstream in(ReadTextFile(log));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      if (json::parse(line).at("step").get<int64_t>() < step) kept.push_back(line);
    } catch (const json::exception&) {
      break;  // the file is written whole, so this would be foreign text: stop there
    }
  }
  return kept;
}

void WriteLog(const fs::path& log, const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  WriteFileAtomically(log, text);
}

double LearningRate(const TrainOptimOptions& o, int64_t epoch) {
  const int64_t decays = epoch / o.lr_step_epochs;  // whole steps of the schedule
  return o.lr * std::pow(o.lr_gamma, static_cast<double>(decays));
}

bool GradientsFinite(net::DevNet& model) {
  for (const auto& p : model->parameters()) {
    if (p.grad().defined() && !torch::isfinite(p.grad()).all().item<bool>()) return false;
  }
  return true;
}

}  // namespace

TrainSummary RunTraining(const TrainConfig& config, const fs::path& out, bool resume,
                         const TrainHooks& hooks) {
  torch::set_num_threads(config.optim.threads);
  const auto dataset = OpenTriplets(config.data);
  fs::create_directories(out);
  if (!resume && fs::exists(out / "checkpoints" / "latest")) {
    throw ConfigError(out, 0,
                      "holds a training already: pass --resume to continue it, or "
                      "choose another --out");
  }
  torch::manual_seed(config.optim.seed);
  net::DevNet model{nullptr};
  ModelSpec spec = config.model;
  if (!config.init_model.empty()) {
    model = net::LoadModel(config.init_model, &spec);
  } else {
    net::DevNetConfig nc = net::ConfigFromSpec(spec);
    try {
      nc.Validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError("model", 0, e.what());
    }
    model = net::DevNet(nc);
    if (config.init_forward_m != 0.0) {
      model->pose_decoder->SetInitialTranslation(0.0, 0.0, -config.init_forward_m);
    }
  }
  spec.storage = "float32";  // checkpoints keep full precision
  spec.note = fmt::format("devo train, data {}, seed {}", dataset->Describe(), config.optim.seed);
  if (!config.init_model.empty()) {
    spec.note += fmt::format(", continued from {} (its step {})", config.init_model, spec.step);
  }
  TrainSummary summary;
  int64_t step = 0;
  const fs::path log_path = out / "train_log.jsonl";
  std::vector<std::string> log_lines;
  std::optional<Checkpoint> latest;
  if (resume) {
    latest = FindLatest(out);
    if (!latest) throw ConfigError(out, 0, "--resume: no checkpoint found in this folder");
    ModelSpec saved;
    model = net::LoadModel(latest->dir, &saved);
  }
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(config.optim.lr));
  if (latest) {
    try {
      torch::load(optimizer, (latest->dir / "optimizer.pt").string());
    } catch (const c10::Error& e) {
      throw IoError(latest->dir / "optimizer.pt", 0, "cannot read the optimiser state");
    }
    step = latest->step;
    summary.bad_steps = latest->bad_steps;
    summary.resumed_from = step;
    log_lines = LogLinesBefore(log_path, step);
    log::Info(fmt::format("resuming {} from step {}", out.string(), step));
  }
  model->train();
  // The architecture actually trained: with init_model (or --resume) the model's own, whose
  // resolution the batches must have, whatever the config's model section says.
  TrainConfig run = config;
  run.model = spec;
  ConfigWriter writer;
  WriteTrainConfig(run, &writer);
  WriteFileAtomically(out / "config.yaml", writer.Yaml());

  BatchLoader loader(*dataset, run, step);
  const int64_t total_steps = config.optim.max_steps > 0
                                  ? config.optim.max_steps
                                  : config.optim.epochs * loader.steps_per_epoch();
  log::Info(fmt::format("training on {}: {} steps of {} ({} per epoch)", dataset->Describe(),
                        total_steps, config.optim.batch_size, loader.steps_per_epoch()));
  std::optional<Progress> progress;
  if (hooks.show_progress) progress.emplace("steps", static_cast<size_t>(total_steps - step));

  const auto start = std::chrono::steady_clock::now();
  int consecutive_bad = 0;
  std::vector<double> recent;
  const int64_t first = step;
  for (; step < total_steps; ++step) {
    const int64_t epoch = step / loader.steps_per_epoch();
    const double lr = LearningRate(config.optim, epoch);
    for (auto& group : optimizer.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
    const Batch batch = loader.Next();
    torch::manual_seed(StepSeed(config.optim.seed, step));  // dropout, if the decoder has it
    auto gen = at::detail::createCPUGenerator(StepSeed(config.optim.seed ^ 0xA5A5ULL, step));
    const net::Planes planes = TrainingPlanes(model->config(), batch.colour.size(0), gen);
    LossTerms terms = ComputeLoss(model, batch, planes, config.loss);
    const double total = terms.total.item<double>();
    bool good = std::isfinite(total);
    optimizer.zero_grad();
    if (good) {
      terms.total.backward();
      good = GradientsFinite(model);
    }
    if (good) {
      optimizer.step();
      consecutive_bad = 0;
    } else {
      ++summary.bad_steps;
      ++consecutive_bad;
      optimizer.zero_grad();
      log::Warn(fmt::format("step {}: non-finite loss or gradient, step skipped ({} in a row)",
                            step, consecutive_bad));
      if (consecutive_bad >= config.optim.max_bad_steps) {
        WriteLog(log_path, log_lines);
        throw DataError(fmt::format(
            "training stopped at step {}: {} consecutive steps gave a non-finite loss or "
            "gradient (learning rate {} too high, or bad input images?); the last checkpoint "
            "is in {}",
            step, consecutive_bad, lr, (out / "checkpoints").string()));
      }
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json line{{"step", step},
              {"epoch", epoch},
              {"lr", lr},
              {"loss", good ? total : std::nan("")},
              {"photometric", terms.photometric},
              {"smoothness", terms.smoothness},
              {"depth_consistency", terms.depth_consistency},
              {"brightness", terms.brightness},
              {"automask_kept", terms.automask_kept},
              {"occlusion_kept", terms.occlusion_kept},
              {"skipped", !good},
              {"seconds", elapsed}};
    log_lines.push_back(line.dump());
    if (good) {
      recent.push_back(total);
      if (recent.size() > 50) recent.erase(recent.begin());
    }
    if (hooks.on_step) hooks.on_step(step, total);
    if (progress) progress->Advance();
    const int64_t done = step + 1;
    if (done % config.optim.checkpoint_every == 0 || done == total_steps) {
      SaveCheckpoint(out, model, optimizer, spec, done, summary.bad_steps);
      WriteLog(log_path, log_lines);
    } else if (done % config.optim.log_every == 0) {
      WriteLog(log_path, log_lines);
    }
    if (done < total_steps && hooks.stop_requested && hooks.stop_requested()) {
      if (done % config.optim.checkpoint_every != 0) {
        SaveCheckpoint(out, model, optimizer, spec, done, summary.bad_steps);
        WriteLog(log_path, log_lines);
      }
      summary.stopped = true;
      ++step;
      break;
    }
  }
  if (progress) progress->Finish();
  summary.steps = step;
  if (summary.stopped) return summary;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.samples_per_s =
      summary.seconds > 0
          ? static_cast<double>((step - first) * config.optim.batch_size) / summary.seconds
          : 0.0;
  for (double v : recent) summary.final_loss += v / static_cast<double>(recent.size());
  summary.model_dir = out / "model";
  ModelSpec final_spec = spec;
  final_spec.step = step;
  final_spec.storage = config.final_storage;
  model->eval();
  net::SaveModel(summary.model_dir, model, final_spec);
  WriteFileAtomically(out / "summary.json", json{{"steps", summary.steps},
                                                 {"bad_steps", summary.bad_steps},
                                                 {"resumed_from", summary.resumed_from},
                                                 {"seconds", summary.seconds},
                                                 {"samples_per_s", summary.samples_per_s},
                                                 {"final_loss", summary.final_loss},
                                                 {"dataset", dataset->Describe()},
                                                 {"model", summary.model_dir.string()}}
                                                    .dump(2) +
                                                "\n");
  return summary;
}

}  // namespace devo::train
