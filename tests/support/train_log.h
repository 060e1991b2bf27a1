// Reading what `devo train` wrote, for the CLI tests: whole files and the per-step losses of
// train_log.jsonl.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace devo::testing {

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The "loss" of every line of a train_log.jsonl, in order.
inline std::vector<double> TrainLosses(const std::filesystem::path& log) {
  std::vector<double> out;
  std::istringstream in(Slurp(log));
  std::string line;
  while (std::getline(in, line))
    out.push_back(nlohmann::json::parse(line).at("loss").get<double>());
  return out;
}

}  // namespace devo::testing
