#pragma once
/// @file json_numbers.hpp
/// Numbers written as JSON text without building a JSON tree: the big arrays of a result
/// (positions, cell fields) go straight to the output through these, the rest of the document
/// through nlohmann::json. Internals of the `softmanip` command-line tool.

#include <cstddef>
#include <string>

namespace softmanip::cli {

/// Longest text write_json_number produces ("-2.2250738585072014e-308" is 24 characters).
constexpr std::size_t kJsonNumberChars = 32;

/// Writes the shortest decimal text that reads back as exactly `v` (std::to_chars, round trip
/// guaranteed by the standard) at `out`, with ".0" appended when that text is an integer
/// ("3" → "3.0", "-0" → "-0.0"), so every reader sees a floating-point number, as nlohmann::json
/// writes them; non-finite values become `null` (JSON has no inf or NaN). Needs
/// kJsonNumberChars bytes at `out`; returns the end of the text.
char* write_json_number(char* out, double v);

/// Appends write_json_number's text of `v` to `text`.
void append_json_number(std::string& text, double v);

} // namespace softmanip::cli
