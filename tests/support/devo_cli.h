// Runs the devo binary of the build (DevoBinary()) as a user would, with its output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "tests/support/build_paths.h"

namespace devo::testing {

struct DevoResult {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline DevoResult RunDevo(const std::string& args) {
  const std::string cmd = std::string("'") + DevoBinary() + "' " + args + " 2>&1";
  DevoResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  char buf[4096];
  while (pipe && std::fgets(buf, sizeof buf, pipe)) r.output += buf;
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace devo::testing
