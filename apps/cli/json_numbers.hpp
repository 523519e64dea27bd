#pragma once
/// @file json_numbers.hpp
/// The shortest round-trip number text of the JSON outputs: the library's (softmanip/io/json_writer.hpp).

#include "softmanip/io/json_writer.hpp"

namespace softmanip::cli {
using io::append_json_number;
using io::kJsonNumberChars;
using io::write_json_number;
} // namespace softmanip::cli
