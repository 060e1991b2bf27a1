#include "core/train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/common/atomic_file.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/common/progress.h"
#include "core/common/text_parse.h"
#include "core/config/config_reader.h"
#include "core/net/batch_norm.h"
#include "core/net/checkpoint.h"
#include "core/train/batch_loader.h"
#include "core/train/objective.h"
#include "core/train/process_group.h"
#include "core/train/validation.h"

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

// Early stopping's position (TrainValidationOptions), kept in every checkpoint.
struct ValidationState {
  double before = std::nan("");  // the objective before the first step
  double best = std::nan("");
  int64_t best_step = -1;
  int since_best = 0;  // evaluations since the best that did not improve on it enough
  json ToJson() const {
    return json{
        {"before", before}, {"best", best}, {"best_step", best_step}, {"since_best", since_best}};
  }
};

struct Checkpoint {
  fs::path dir;
  int64_t step = 0;
  int64_t bad_steps = 0;
  ValidationState validation;
};

double NumberOrNan(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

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
    if (j.contains("validation")) {
      const json& v = j.at("validation");
      c.validation.before = NumberOrNan(v.at("before"));
      c.validation.best = NumberOrNan(v.at("best"));
      c.validation.best_step = v.at("best_step").get<int64_t>();
      c.validation.since_best = v.at("since_best").get<int>();
    }
  } catch (const json::exception& e) {
    throw IoError(state, 0, fmt::format("malformed checkpoint state: {}", e.what()));
  }
  return c;
}

void SaveCheckpoint(const fs::path& out, net::DevNet& model, torch::optim::Adam& optimizer,
                    const ModelSpec& spec, int64_t step, int64_t bad_steps,
                    const ValidationState& validation) {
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
  WriteFileAtomically(
      tmp / "state.json",
      json{{"step", step}, {"bad_steps", bad_steps}, {"validation", validation.ToJson()}}.dump(2) +
          "\n");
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

// The model, optimiser and position every rank starts from: rank 0 reads the output folder
// (checks, resume), every rank builds the model from the config (or init_model) and then takes
// rank 0's weights, buffers and optimiser state, so a group needs only rank 0's folder.
struct Start {
  std::shared_ptr<TripletDataset> target, replay;
  std::shared_ptr<TripletDataset> dataset;  // target, or target mixed with replay
  net::DevNet model{nullptr};
  net::DevNet teacher{nullptr};  // the initial model, frozen (loss.distillation)
  ModelSpec spec;
  std::optional<Checkpoint> latest;
  std::string optimizer_bytes;  // of the checkpoint resumed from
  ValidationState validation;
};

Start Prepare(const TrainConfig& config, const fs::path& out, bool resume, bool writer) {
  Start st;
  st.target = OpenTriplets(config.data);
  st.dataset = st.target;
  if (config.data.replay_fraction > 0) {
    if (config.data.replay_root.empty()) {
      throw ConfigError("data.replay_root", 0, "data.replay_fraction > 0 needs a replay root");
    }
    TrainDataOptions replay;
    replay.root = config.data.replay_root;
    replay.sequences = config.data.replay_sequences;
    replay.frame_step = config.data.frame_step;
    st.replay = OpenOdometryTriplets(replay);
    st.dataset = MixTriplets(*st.target, *st.replay, config.data.replay_fraction);
  }
  if (writer) {
    fs::create_directories(out);
    if (!resume && fs::exists(out / "checkpoints" / "latest")) {
      throw ConfigError(out, 0,
                        "holds a training already: pass --resume to continue it, or "
                        "choose another --out");
    }
  }
  torch::manual_seed(config.optim.seed);
  st.spec = config.model;
  if (!config.init_model.empty()) {
    st.model = net::LoadModel(config.init_model, &st.spec);
  } else {
    net::DevNetConfig nc = net::ConfigFromSpec(st.spec);
    try {
      nc.Validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError("model", 0, e.what());
    }
    st.model = net::DevNet(nc);
    if (config.init_forward_m != 0.0) {
      st.model->pose_decoder->SetInitialTranslation(0.0, 0.0, -config.init_forward_m);
    }
  }
  if (config.init_blend > 0 && config.init_model.empty()) {
    throw ConfigError("init_blend", 0, "blends the trained model with init_model: set it");
  }
  if (!config.optim.train_pose && config.init_model.empty()) {
    throw ConfigError("optim.train_pose", 0,
                      "false keeps the initial model's pose network: set init_model");
  }
  if (config.loss.distillation > 0) {
    if (config.init_model.empty() || config.data.replay_fraction <= 0) {
      throw ConfigError("loss.distillation", 0,
                        "distillation fine-tunes a model: it needs init_model and "
                        "data.replay_fraction > 0");
    }
    // The initial weights (before a --resume replaces st.model), without reading them again.
    st.teacher = net::CopyModel(st.model);
    st.teacher->eval();
    for (auto& p : st.teacher->parameters()) p.set_requires_grad(false);
  }
  if (resume && writer) {
    st.latest = FindLatest(out);
    if (!st.latest) throw ConfigError(out, 0, "--resume: no checkpoint found in this folder");
    ModelSpec saved;
    st.model = net::LoadModel(st.latest->dir, &saved);
    st.optimizer_bytes = ReadTextFile(st.latest->dir / "optimizer.pt");
    st.validation = st.latest->validation;
  }
  return st;
}

// Whether every rank could start: a rank that could not rethrows its own error, the others
// stop with a PeerError saying so (instead of waiting for it until the timeout).
void AgreeToStart(ProcessGroup& group, const std::exception_ptr& failure) {
  torch::Tensor failed = torch::full({1}, failure ? 1.0 : 0.0, torch::kFloat64);
  group.SumInPlace(failed);
  if (failure) std::rethrow_exception(failure);
  if (failed.item<double>() > 0) {
    throw PeerError(
        fmt::format("rank {} of {}: {} other rank(s) could not start training (their "
                    "own messages say why)",
                    group.rank(), group.size(), failed.item<double>()));
  }
}

// Rank 0's position, weights, buffers and (when resuming) optimiser state onto every rank.
void ShareStart(ProcessGroup& group, Start* st, int64_t* step, int64_t* bad_steps) {
  torch::Tensor position = torch::tensor(
      {*step, *bad_steps, static_cast<int64_t>(st->latest.has_value())}, torch::kInt64);
  group.Broadcast(position);
  *step = position[0].item<int64_t>();
  *bad_steps = position[1].item<int64_t>();
  torch::NoGradGuard no_grad;
  for (auto& p : st->model->parameters()) group.Broadcast(p);
  for (auto& b : st->model->buffers()) group.Broadcast(b);
  if (position[2].item<int64_t>() != 0) group.BroadcastBytes(&st->optimizer_bytes);
  ValidationState& v = st->validation;
  torch::Tensor validation = torch::tensor(
      {v.before, v.best, static_cast<double>(v.best_step), static_cast<double>(v.since_best)},
      torch::kFloat64);
  group.Broadcast(validation);
  v.before = validation[0].item<double>();
  v.best = validation[1].item<double>();
  v.best_step = static_cast<int64_t>(validation[2].item<double>());
  v.since_best = static_cast<int>(validation[3].item<double>());
}

// The objective plus loss.distillation times the distillation term of the batch's replayed
// samples (their target frames as the model saw them, the step's planes) against `teacher`.
LossTerms WithDistillation(net::DevNet& teacher, const Batch& batch, const net::Planes& planes,
                           const Predictions& predictions, double weight, LossTerms terms) {
  const torch::Tensor rows = batch.replay.nonzero().view({-1});
  if (rows.numel() == 0) return terms;
  torch::Tensor reference;
  {
    torch::NoGradGuard no_grad;
    const net::Planes p{planes.depth.index_select(0, rows), planes.disparity.index_select(0, rows)};
    reference = teacher
                    ->PredictDepth(batch.colour_aug.select(1, 0).index_select(0, rows), p,
                                   batch.k.index_select(0, rows), false)
                    .render[0]
                    .depth;
  }
  const torch::Tensor term = DistillationLoss(
      predictions.target.render[0].depth.index_select(0, rows), reference, batch.colour.size(0));
  terms.total = terms.total + weight * term;
  terms.distillation = term.item<double>();
  return terms;
}

// `model` as the best model so far (out/best, through a rename).
void SaveBest(const fs::path& out, net::DevNet& model, const ModelSpec& spec, int64_t step) {
  const fs::path dir = out / "best";
  const fs::path tmp = out / "best.partial";
  fs::remove_all(tmp);
  ModelSpec s = spec;
  s.step = step;
  net::SaveModel(tmp, model, s);
  fs::remove_all(dir);
  fs::rename(tmp, dir);
}

TrainSummary Train(const TrainConfig& config, const fs::path& out, bool resume,
                   const TrainHooks& hooks, ProcessGroup* group) {
  if (config.forgetting_budget > 0 && (config.init_blend <= 0 || !hooks.forgetting_error)) {
    throw ConfigError("forgetting_budget", 0,
                      "guards init_blend with a forgetting check: it needs init_blend > 0 and "
                      "the check (devo adapt gives one)");
  }

  const int rank = group != nullptr ? group->rank() : 0;
  const int world = group != nullptr ? group->size() : 1;
  const bool writer = rank == 0;
  Start st;
  std::exception_ptr failure;
  try {
    st = Prepare(config, out, resume, writer);
  } catch (const std::exception&) {
    if (group == nullptr) throw;
    failure = std::current_exception();
  }
  if (group != nullptr) AgreeToStart(*group, failure);
  net::DevNet& model = st.model;
  ModelSpec spec = st.spec;
  const auto& dataset = st.dataset;
  spec.storage = "float32";  // checkpoints keep full precision
  spec.note = fmt::format("devo train, data {}, seed {}", dataset->Describe(), config.optim.seed);
  if (world > 1) spec.note += fmt::format(", {} data-parallel ranks", world);
  if (!config.init_model.empty()) {
    spec.note += fmt::format(", continued from {} (its step {})", config.init_model, spec.step);
  }
  TrainSummary summary;
  int64_t step = st.latest ? st.latest->step : 0;
  int64_t bad_steps = st.latest ? st.latest->bad_steps : 0;
  if (group != nullptr) ShareStart(*group, &st, &step, &bad_steps);
  const fs::path log_path = out / "train_log.jsonl";
  std::vector<std::string> log_lines;
  // The weights trained: all, or (optim.train_pose false) all but the pose network's, which
  // then need no gradient at all.
  if (!config.optim.train_pose) {
    for (auto& p : model->pose_encoder->parameters()) p.set_requires_grad(false);
    for (auto& p : model->pose_decoder->parameters()) p.set_requires_grad(false);
  }
  std::vector<torch::Tensor> trained;
  for (const auto& p : model->parameters()) {
    if (p.requires_grad()) trained.push_back(p);
  }
  torch::optim::Adam optimizer(trained, torch::optim::AdamOptions(config.optim.lr));
  if (st.latest || !st.optimizer_bytes.empty()) {  // resuming (rank 0 read it, or got it)
    const fs::path where = st.latest ? st.latest->dir / "optimizer.pt" : fs::path("optimizer.pt");
    try {
      std::istringstream bytes(st.optimizer_bytes);
      torch::load(optimizer, bytes);
    } catch (const c10::Error& e) {
      throw IoError(where, 0, "cannot read the optimiser state");
    }
    summary.bad_steps = bad_steps;
    summary.resumed_from = step;
    if (writer) {
      log_lines = LogLinesBefore(log_path, step);
      log::Info(fmt::format("resuming {} from step {}", out.string(), step));
    }
  }
  if (group != nullptr) {
    net::SetCrossProcessSum(*model, group->BatchNormSum());  // synchronised BatchNorm
  }
  model->train();
  if (config.optim.freeze_batch_norm) net::FreezeStatistics(*model);
  if (!config.optim.train_pose) {  // its BatchNorm statistics stay the initial model's too
    model->pose_encoder->eval();
    model->pose_decoder->eval();
  }
  // The architecture actually trained: with init_model (or --resume) the model's own, whose
  // resolution the batches must have, whatever the config's model section says.
  TrainConfig run = config;
  run.model = spec;
  if (writer) {
    ConfigWriter writer_yaml;
    WriteTrainConfig(run, &writer_yaml);
    WriteFileAtomically(out / "config.yaml", writer_yaml.Yaml());
  }

  BatchLoader loader(*dataset, run, step, rank, world);
  // Early stopping: every rank evaluates the whole (small) set, so all decide alike.
  const TrainValidationOptions& vo = config.validation;
  std::optional<ValidationSet> validation_set;
  if (vo.every > 0) {
    validation_set.emplace(*st.target, vo, spec.height, spec.width, config.optim.batch_size,
                           model->config(), config.optim.seed ^ 0x5EEDULL);
  }
  ValidationState& val = st.validation;
  // Evaluates the model after `at_step` steps; true when patience has run out.
  const auto evaluate = [&](int64_t at_step, double* loss) {
    const double v = validation_set->Loss(model, config.loss);
    *loss = v;
    if (at_step == 0) val.before = v;
    const bool first = val.best_step < 0;
    if (first || v < val.best * (1 - vo.min_improvement)) {
      val.since_best = 0;
    } else {
      ++val.since_best;
    }
    if (first || v < val.best) {
      val.best = v;
      val.best_step = at_step;
      if (writer) SaveBest(out, model, spec, at_step);
    }
    return val.since_best >= vo.patience;
  };
  const int64_t total_steps = config.optim.max_steps > 0
                                  ? config.optim.max_steps
                                  : config.optim.epochs * loader.steps_per_epoch();
  const int64_t shard_size = config.optim.batch_size / world;
  if (writer) {
    log::Info(fmt::format("training on {}: {} steps of {} ({} per epoch){}", dataset->Describe(),
                          total_steps, config.optim.batch_size, loader.steps_per_epoch(),
                          world > 1 ? fmt::format(", {} ranks of {}", world, shard_size) : ""));
  }
  std::optional<Progress> progress;
  if (hooks.show_progress && writer) {
    progress.emplace("steps", static_cast<size_t>(total_steps - step));
  }
  const double fraction = 1.0 / static_cast<double>(world);
  BatchShard shard;
  shard.fraction = fraction;
  shard.sum_over_ranks = [group](const torch::Tensor& t) { return group->Sum(t); };

  const auto start = std::chrono::steady_clock::now();
  int consecutive_bad = 0;
  std::vector<double> recent;
  const int64_t first = step;
  if (validation_set && step == 0 && val.best_step < 0) {
    double v = 0;
    evaluate(0, &v);
    if (writer) {
      log::Info(fmt::format("validation objective before training: {:.5f} ({} triplets)", v,
                            validation_set->samples()));
    }
  }
  for (; step < total_steps; ++step) {
    const int64_t epoch = step / loader.steps_per_epoch();
    const double lr = LearningRate(config.optim, epoch);
    for (auto& group_options : optimizer.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group_options.options()).lr(lr);
    }
    const Batch batch = loader.Next();
    torch::manual_seed(StepSeed(config.optim.seed, step));  // dropout, if the decoder has it
    auto gen = at::detail::createCPUGenerator(StepSeed(config.optim.seed ^ 0xA5A5ULL, step));
    // The planes of the global batch (a function of seed and step), this rank's rows of them.
    net::Planes planes = TrainingPlanes(model->config(), config.optim.batch_size, gen);
    if (world > 1) {
      planes.depth = planes.depth.narrow(0, rank * shard_size, shard_size).contiguous();
      planes.disparity = planes.disparity.narrow(0, rank * shard_size, shard_size).contiguous();
    }
    const Predictions predictions = Predict(model, batch, planes, config.loss);
    LossTerms terms = ComputeLoss(batch, predictions, planes, config.loss, model->config().render,
                                  group != nullptr ? &shard : nullptr);
    if (st.teacher) {
      terms =
          WithDistillation(st.teacher, batch, planes, predictions, config.loss.distillation, terms);
    }
    double total = terms.total.item<double>();
    if (group != nullptr) {
      // The global batch's terms: the fraction-weighted sum of every rank's.
      torch::Tensor v =
          torch::tensor(
              {total, terms.photometric, terms.smoothness, terms.depth_consistency,
               terms.brightness, terms.automask_kept, terms.occlusion_kept, terms.distillation},
              torch::kFloat64) *
          fraction;
      group->SumInPlace(v);
      total = v[0].item<double>();
      terms.photometric = v[1].item<double>();
      terms.smoothness = v[2].item<double>();
      terms.depth_consistency = v[3].item<double>();
      terms.brightness = v[4].item<double>();
      terms.automask_kept = v[5].item<double>();
      terms.occlusion_kept = v[6].item<double>();
      terms.distillation = v[7].item<double>();
    }
    bool good = std::isfinite(total);
    optimizer.zero_grad();
    if (good) {
      if (group != nullptr) {
        // Each rank's share of the global objective; the gradients are summed over the ranks.
        (terms.total * fraction).backward();
        group->SumGradients(*model);
      } else {
        terms.total.backward();
      }
      good = GradientsFinite(model);
    }
    if (good) {
      optimizer.step();
      consecutive_bad = 0;
    } else {
      ++summary.bad_steps;
      ++consecutive_bad;
      optimizer.zero_grad();
      if (writer) {
        log::Warn(fmt::format("step {}: non-finite loss or gradient, step skipped ({} in a row)",
                              step, consecutive_bad));
      }
      if (consecutive_bad >= config.optim.max_bad_steps) {
        if (writer) WriteLog(log_path, log_lines);
        throw DataError(fmt::format(
            "training stopped at step {}: {} consecutive steps gave a non-finite loss or "
            "gradient (learning rate {} too high, or bad input images?); the last checkpoint "
            "is in {}",
            step, consecutive_bad, lr, (out / "checkpoints").string()));
      }
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int64_t done = step + 1;
    const bool out_of_time =
        config.optim.max_minutes > 0 && elapsed >= config.optim.max_minutes * 60;
    bool plateau = false;
    double validation_loss = std::nan("");
    if (validation_set && (done % vo.every == 0 || done == total_steps || out_of_time)) {
      plateau = evaluate(done, &validation_loss);
    }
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
    if (!std::isnan(validation_loss)) line["validation"] = validation_loss;
    if (st.teacher) line["distillation"] = terms.distillation;
    if (writer) log_lines.push_back(line.dump());
    if (good) {
      recent.push_back(total);
      if (recent.size() > 50) recent.erase(recent.begin());
    }
    if (hooks.on_step) hooks.on_step(step, total);
    if (progress) progress->Advance();
    // The log first: a checkpoint's steps are always in the log (a kill between the two
    // leaves lines past the checkpoint, which --resume drops and writes again).
    if (writer && (done % config.optim.checkpoint_every == 0 || done == total_steps)) {
      WriteLog(log_path, log_lines);
      SaveCheckpoint(out, model, optimizer, spec, done, summary.bad_steps, val);
    } else if (writer && done % config.optim.log_every == 0) {
      WriteLog(log_path, log_lines);
    }
    bool stop = done < total_steps && hooks.stop_requested && hooks.stop_requested();
    bool finish = done < total_steps && (plateau || out_of_time);
    if (group != nullptr && done < total_steps) {
      // A signal to any rank stops the whole group after the same step; so does one rank's
      // clock (plateau is decided alike on every rank).
      const torch::Tensor flags =
          group->Sum(torch::tensor({stop ? 1.0 : 0.0, out_of_time ? 1.0 : 0.0}, torch::kFloat64));
      stop = flags[0].item<double>() > 0;
      finish = !stop && (plateau || flags[1].item<double>() > 0);
    }
    if (stop || finish) {
      if (writer && done % config.optim.checkpoint_every != 0) {
        WriteLog(log_path, log_lines);
        SaveCheckpoint(out, model, optimizer, spec, done, summary.bad_steps, val);
      }
      summary.stopped = stop;
      summary.stop_reason = stop ? "signal" : plateau ? "plateau" : "time";
      if (writer && finish) {
        log::Info(plateau ? fmt::format("validation: no improvement of {:.1f} % in {} evaluations, "
                                        "stopping after step {} (best: step {})",
                                        100 * vo.min_improvement, vo.patience, done, val.best_step)
                          : fmt::format("optim.max_minutes ({}) reached after step {}",
                                        config.optim.max_minutes, done));
      }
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
  if (!writer) return summary;
  summary.validation_before = val.before;
  summary.validation_best = val.best;
  summary.best_step = val.best_step;
  summary.model_dir = out / "model";
  ModelSpec final_spec = spec;
  final_spec.step = step;
  final_spec.storage = config.final_storage;
  summary.validation_final = val.best;
  auto save_final = [&](net::DevNet& m) {
    m->eval();
    if (config.init_blend <= 0) {
      net::SaveModel(summary.model_dir, m, final_spec);
      return;
    }
    // The distillation teacher is a copy of the initial weights already; otherwise read them.
    net::DevNet initial = st.teacher ? st.teacher : net::LoadModel(config.init_model);
    const bool guarded = config.forgetting_budget > 0;
    // Writes the blend with `share` of the initial weights to model/ (in place of m unless
    // the guard may need m again for a larger share).
    const auto write_blend = [&](double share) {
      net::DevNet blend = guarded ? net::CopyModel(m) : m;
      net::BlendModels(blend, initial, share);
      ModelSpec spec = final_spec;
      spec.note += fmt::format("; weights {:.2g} x the initial model's + {:.2g} x the trained ones",
                               share, 1 - share);
      net::SaveModel(summary.model_dir, blend, spec);
      summary.init_blend = share;
      return blend;
    };
    net::DevNet blend = write_blend(config.init_blend);
    if (guarded) {
      constexpr double kStep = 0.1, kMaxShare = 0.9;
      summary.forgetting_initial = hooks.forgetting_error(config.init_model);
      const double bound = summary.forgetting_initial * (1 + config.forgetting_budget);
      for (;;) {
        const double error = hooks.forgetting_error(summary.model_dir);
        summary.forgetting.emplace_back(summary.init_blend, error);
        log::Info(
            fmt::format("forgetting check: {:.4f} with {:.2g} of the initial weights "
                        "(initial model {:.4f}, bound {:.4f})",
                        error, summary.init_blend, summary.forgetting_initial, bound));
        if (error <= bound || summary.init_blend >= kMaxShare - 1e-9) break;
        blend = write_blend(std::min(kMaxShare, summary.init_blend + kStep));
      }
    }
    if (validation_set) summary.validation_final = validation_set->Loss(blend, config.loss);
  };
  if (validation_set && val.best_step >= 0 && fs::exists(out / "best" / "meta.json")) {
    // The best model evaluated, not the last one.
    net::DevNet best = net::LoadModel(out / "best");
    final_spec.step = val.best_step;
    save_final(best);
  } else {
    save_final(model);
  }
  json s{{"steps", summary.steps},
         {"bad_steps", summary.bad_steps},
         {"resumed_from", summary.resumed_from},
         {"seconds", summary.seconds},
         {"samples_per_s", summary.samples_per_s},
         {"final_loss", summary.final_loss},
         {"dataset", dataset->Describe()},
         {"stop_reason", summary.stop_reason},
         {"model", summary.model_dir.string()}};
  if (validation_set) {
    s["validation"] = {{"before", val.before},
                       {"best", val.best},
                       {"best_step", val.best_step},
                       {"final", summary.validation_final},
                       {"samples", validation_set->samples()}};
  }
  if (world > 1) s["ranks"] = world;
  if (config.init_blend > 0) s["init_blend"] = summary.init_blend;
  if (!summary.forgetting.empty()) {
    json tried = json::array();
    for (const auto& [share, error] : summary.forgetting) tried.push_back({share, error});
    s["forgetting"] = {{"budget", config.forgetting_budget},
                       {"initial", summary.forgetting_initial},
                       {"tried", tried}};
  }
  WriteFileAtomically(out / "summary.json", s.dump(2) + "\n");
  return summary;
}

}  // namespace

TrainSummary RunTraining(const TrainConfig& config, const fs::path& out, bool resume,
                         const TrainHooks& hooks, const DistributedOptions& distributed) {
  torch::set_num_threads(config.optim.threads);
  if (!distributed.enabled()) {
    if (distributed.rank != 0) {
      throw ConfigError("--rank", 0,
                        fmt::format("rank {} without a group (--world-size {})", distributed.rank,
                                    distributed.world_size));
    }
    return Train(config, out, resume, hooks, nullptr);
  }
  if (config.optim.batch_size % distributed.world_size != 0) {
    throw ConfigError("optim.batch_size", 0,
                      fmt::format("a global batch of {} cannot be split into {} equal shards",
                                  config.optim.batch_size, distributed.world_size));
  }
  ProcessGroup group(distributed);
  try {
    return Train(config, out, resume, hooks, &group);
  } catch (const PeerError&) {
    throw;
  } catch (const std::exception&) {
    // A collective that failed inside autograd's backward arrives as whatever the engine
    // rethrows: the group knows what happened.
    if (group.broken()) throw PeerError(group.failure());
    throw;
  }
}

}  // namespace devo::train
