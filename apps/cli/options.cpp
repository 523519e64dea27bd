// Command-line helpers: argument normalization, number lists (output path checks: json_io.cpp).

#include "cli.hpp"

#include "softmanip/ik/ik_settings.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <unistd.h>

namespace softmanip::cli {

namespace fs = std::filesystem;

const char* const exit_status_help =
    "Exit status:\n"
    "  0  success\n"
    "  1  a check failed (check-derivatives, check-gradient)\n"
    "  2  bad input: scene error, bad option, unsupported output extension, unwritable output path\n"
    "  3  a solve failed (statics did not converge, a dynamics step failed, non-finite result)\n"
    "     (ik: unreachable targets and the iteration limit are not failures; they exit 0)\n"
    "  4  out of memory (the scene would not fit, or an allocation failed), or an internal error\n"
    "     (a bug in softmanip)\n"
    "On a status other than 0 and 1 no output file is written.\n"
    "Errors are reported on stderr as \"softmanip: error: <where>: <problem>\", where <where> is a\n"
    "JSON path in the scene (\"/handles/1/box\") or a command-line option (\"--control\").";

const std::vector<std::string_view> numeric_options = {"--control",        "--targets",    "--timestep",
                                                       "--step",           "--tolerance",  "--max-iterations",
                                                       "--load-steps",     "--max-stretch"};

const char* const regularize_option = "--regularize";

std::string default_regularize_text() {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", kDefaultRegularizerWeight);
  return text;
}

namespace {

bool starts_like_negative_number(std::string_view s) {
  return s.size() >= 2 && s[0] == '-' && (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.');
}

/// The whole of `s` reads as one number (finite or not): the value of an optional-value option
/// rather than the next positional or flag.
bool reads_as_number(std::string_view s) {
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) s.remove_prefix(1);
  if (s.empty()) return false;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return (ec == std::errc() || ec == std::errc::result_out_of_range) && end == s.data() + s.size();
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

} // namespace

std::vector<std::string> normalize_arguments(int argc, const char* const* argv) {
  std::vector<std::string> out;
  out.reserve(static_cast<std::size_t>(std::max(argc, 1)));
  out.emplace_back(argc > 0 ? argv[0] : "softmanip");
  bool positional_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--") positional_only = true;
    if (!positional_only && a == regularize_option) {
      // Always hand CLI11 an explicit value, so that it never takes a positional for the weight.
      if (i + 1 < argc && reads_as_number(argv[i + 1])) {
        out.push_back(std::string(a) + "=" + argv[i + 1]);
        ++i;
      } else {
        out.push_back(std::string(a) + "=" + default_regularize_text());
      }
      continue;
    }
    const bool numeric = std::find(numeric_options.begin(), numeric_options.end(), a) != numeric_options.end();
    if (!positional_only && numeric && i + 1 < argc && starts_like_negative_number(argv[i + 1])) {
      out.push_back(std::string(a) + "=" + argv[i + 1]);
      ++i;
      continue;
    }
    out.emplace_back(a);
  }
  return out;
}

Eigen::VectorXd parse_number_list(const std::string& option, const std::string& text) {
  std::vector<double> values;
  const std::string_view all = trim(text);
  if (!all.empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = all.find(',', start);
      const std::string_view raw = all.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                                     : comma - start);
      std::string_view item = trim(raw);
      const std::size_t position = values.size() + 1;
      if (item.empty())
        throw InputError(option, "value " + std::to_string(position) + " is empty in \"" + excerpt(text) + "\"");
      std::string_view digits = item;
      if (digits.front() == '+') digits.remove_prefix(1);
      double v = 0.0;
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (ec == std::errc::result_out_of_range && end == digits.data() + digits.size())
        throw InputError(option, "value " + std::to_string(position) + " (\"" + excerpt(item) +
                                     "\") is out of range");
      if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty())
        throw InputError(option, "value " + std::to_string(position) + " (\"" + excerpt(item) +
                                     "\") is not a number");
      if (!std::isfinite(v))
        throw InputError(option, "value " + std::to_string(position) + " (\"" + excerpt(item) +
                                     "\") is not finite");
      values.push_back(v);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

Eigen::VectorXd parse_control(const std::string& text, bool given, const Scene& scene) {
  if (!given) return scene.control;
  Eigen::VectorXd u = parse_number_list("--control", text);
  check_control(scene, u, "--control"); // length, bounds, scales: the library's words, as in Python
  return u;
}

} // namespace softmanip::cli
