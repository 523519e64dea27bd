// Shortest round-trip number text for JSON outputs (see json_numbers.hpp).

#include "json_numbers.hpp"

#include <charconv>
#include <cmath>
#include <cstring>

namespace softmanip::cli {

char* write_json_number(char* out, double v) {
  if (!std::isfinite(v)) {
    std::memcpy(out, "null", 4);
    return out + 4;
  }
  // Shortest representation (no format argument): the fewest digits that parse back to v.
  const std::to_chars_result r = std::to_chars(out, out + kJsonNumberChars - 2, v);
  char* end = r.ptr;
  bool integral = true;
  for (const char* p = out; p != end; ++p)
    if (*p == '.' || *p == 'e') {
      integral = false;
      break;
    }
  if (integral) {
    end[0] = '.';
    end[1] = '0';
    end += 2;
  }
  return end;
}

void append_json_number(std::string& text, double v) {
  char buffer[kJsonNumberChars];
  text.append(buffer, write_json_number(buffer, v));
}

} // namespace softmanip::cli
