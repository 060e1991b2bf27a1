// Helpers to check that bad input throws the right typed error naming file and line.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "core/common/error.h"

#define EXPECT_INPUT_ERROR(statement, ErrorType, expected_line, substring)             \
  do {                                                                                 \
    try {                                                                              \
      statement;                                                                       \
      ADD_FAILURE() << "expected " #ErrorType " from " #statement;                     \
    } catch (const ErrorType& e) {                                                     \
      EXPECT_EQ(e.line(), (expected_line)) << e.what();                                \
      EXPECT_NE(std::string(e.what()).find(substring), std::string::npos) << e.what(); \
    }                                                                                  \
  } while (false)
