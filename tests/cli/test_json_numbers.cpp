// The CLI's number writer (apps/cli/json_numbers.cpp): every finite double is written as text that
// reads back as exactly the same double (bit for bit, sign of zero included), through strtod and
// through nlohmann::json (the readers of result files); as short as the shortest round-trip text;
// always a JSON number with a fraction or exponent; null for inf and NaN.
#include <gtest/gtest.h>

#include "json_numbers.hpp"

#include <nlohmann/json.hpp>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using softmanip::cli::append_json_number;

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// Writes v, reads it back both ways and checks the bits; returns the text.
std::string round_trip(double v) {
  std::string text;
  append_json_number(text, v);
  EXPECT_LE(text.size(), softmanip::cli::kJsonNumberChars) << text;
  char* end = nullptr;
  const double back = std::strtod(text.c_str(), &end);
  EXPECT_EQ(*end, '\0') << "unparsed rest of \"" << text << "\"";
  EXPECT_EQ(bits(back), bits(v)) << "strtod(\"" << text << "\") is not " << v;
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_TRUE(j.is_number_float()) << text << " must read as a floating-point number";
  EXPECT_EQ(bits(j.get<double>()), bits(v)) << "nlohmann reads \"" << text << "\" differently";
  // Never longer than the shortest text %.{p}g finds, plus the ".0" of an integer.
  for (int p = 1; p <= 17; ++p) {
    char shortest[64];
    std::snprintf(shortest, sizeof shortest, "%.*g", p, v);
    if (std::strtod(shortest, nullptr) == v && bits(std::strtod(shortest, nullptr)) == bits(v)) {
      EXPECT_LE(text.size(), std::strlen(shortest) + 2) << text << " vs " << shortest;
      break;
    }
  }
  return text;
}

TEST(JsonNumbers, EdgeValuesRoundTripExactly) {
  const double edge[] = {0.0,
                         -0.0,
                         1.0,
                         -1.0,
                         0.1,
                         1.0 / 3.0,
                         1e308,
                         -1e308,
                         DBL_MAX,
                         -DBL_MAX,
                         DBL_MIN,
                         std::nextafter(DBL_MIN, 0.0), // largest subnormal
                         std::numeric_limits<double>::denorm_min(),
                         -std::numeric_limits<double>::denorm_min(),
                         4.9406564584124654e-324 * 3,
                         1e21,
                         1e22,
                         123456789012345680000.0,
                         9007199254740993.0, // 2^53 + 1 rounds to 2^53
                         std::nextafter(1.0, 2.0),
                         std::nextafter(1.0, 0.0),
                         0.45,
                         -8.177876541462084e-07,
                         2.2250738585072014e-308,
                         5e-324};
  for (const double v : edge) round_trip(v);
}

TEST(JsonNumbers, FormIsJsonWithAFractionOrExponent) {
  EXPECT_EQ(round_trip(0.0), "0.0");
  EXPECT_EQ(round_trip(-0.0), "-0.0"); // the sign of zero survives
  EXPECT_EQ(round_trip(3.0), "3.0");
  EXPECT_EQ(round_trip(0.5), "0.5");
  EXPECT_EQ(round_trip(1e-05), "1e-05");
  EXPECT_EQ(round_trip(1e308), "1e+308");
  EXPECT_EQ(round_trip(5e-324), "5e-324");
  std::string text;
  append_json_number(text, std::numeric_limits<double>::infinity());
  append_json_number(text, -std::numeric_limits<double>::infinity());
  append_json_number(text, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(text, "nullnullnull");
}

TEST(JsonNumbers, RandomBitPatternsRoundTripExactly) {
  std::mt19937_64 gen(20261216);
  int checked = 0;
  for (int k = 0; k < 200000; ++k) {
    const std::uint64_t b = gen();
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (!std::isfinite(v)) continue;
    std::string text;
    append_json_number(text, v);
    char* end = nullptr;
    const double back = std::strtod(text.c_str(), &end);
    ASSERT_EQ(*end, '\0') << text;
    ASSERT_EQ(bits(back), b) << text;
    ++checked;
  }
  EXPECT_GT(checked, 190000);
  // Values of the size of positions and fields: uniform in [-2, 2] and log-uniform magnitudes.
  std::uniform_real_distribution<double> unit(-2.0, 2.0), exponent(-320.0, 308.0);
  for (int k = 0; k < 20000; ++k) {
    round_trip(unit(gen));
    round_trip(std::pow(10.0, exponent(gen)));
  }
}

} // namespace
