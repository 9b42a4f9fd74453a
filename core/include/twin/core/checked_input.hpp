// What every reader of the user's files shares: a line read that cannot be made
// to swallow a whole file, and one way to say a value is out of range.
//
// A file is the user's, so nothing in it is trusted: a value that is finite but
// absurd (1e308 deg) turns into NaN a few steps later, far from the file, and a
// "line" of a gigabyte without a newline would otherwise be read whole first.
#pragma once

#include <cmath>
#include <cstdio>
#include <istream>
#include <stdexcept>
#include <string>

namespace twin::core {

// No line of any of our text formats comes near this; a longer one is not ours.
constexpr std::size_t kMaxLineBytes = 64 * 1024;

// Reads one line into `line` without its '\n' and without the '\r' of a CRLF file
// (an editor's line ends are not an error). Returns false at the end of the file.
// Throws std::runtime_error("<file>:<line_number>: line longer than 64 KiB") as
// soon as that many bytes pass without a newline, having read no further.
inline bool read_line(std::istream& in, std::string& line, const std::string& file, long line_number) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  if (!buf) return false;
  for (;;) {
    const int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      if (line.empty()) return false;
      break;
    }
    if (c == '\n') break;
    if (line.size() == kMaxLineBytes)
      throw std::runtime_error(file + ":" + std::to_string(line_number) + ": line longer than " +
                               std::to_string(kMaxLineBytes / 1024) + " KiB: not a text file of ours");
    line += static_cast<char>(c);
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

// A value as a message shows it: every digit that matters, and nan or inf as such
// (never the 0 a failed parse leaves).
inline std::string format_value(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

// "" if lo <= v <= hi (so never for NaN or inf), else why not, in one phrase:
// "<v> is outside [lo, hi] <unit>". What is checked and where is the caller's.
inline std::string out_of_range(double v, double lo, double hi, const std::string& unit) {
  if (v >= lo && v <= hi) return "";
  return (std::isfinite(v) ? format_value(v) : format_value(v) + " (not a finite number)") + " is outside [" +
         format_value(lo) + ", " + format_value(hi) + "]" + (unit.empty() ? "" : " " + unit);
}

}  // namespace twin::core
