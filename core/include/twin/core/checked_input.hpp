// What every reader of the user's files shares: a line read that cannot be made
// to swallow a whole file, and one way to say a value is out of range.
//
// A file is the user's, so nothing in it is trusted: a value that is finite but
// absurd (1e308 deg) turns into NaN a few steps later, far from the file, and a
// "line" of a gigabyte without a newline would otherwise be read whole first.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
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
    if (line.size() == kMaxLineBytes) {
      // A line of exactly the limit, in a CRLF file: its '\r' is the line end's.
      if (c == '\r' && buf->sgetc() == '\n') {
        buf->sbumpc();
        return true;
      }
      throw std::runtime_error(file + ":" + std::to_string(line_number) + ": line longer than " +
                               std::to_string(kMaxLineBytes / 1024) + " KiB: not a text file of ours");
    }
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

// Caps for a file read whole, by kind. Each is far above any file of that kind the
// project writes or ships, so a file past it is the wrong file, and refusing it by
// its size keeps a 1 GB file from taking gigabytes of memory before its error.
constexpr std::size_t kMiB = std::size_t{1} << 20;
// Configs, the URDF, cell, tool, program and target-stream files, tune.json: the
// shipped ones are a few kB (the URDF 7.5 kB).
constexpr std::size_t kMaxConfigBytes = 4 * kMiB;
// Learned model and envelope files and a campaign's result files: the biggest
// that `twin train` writes on the thesis's grid is 3.3 MB (an XGBoost model).
constexpr std::size_t kMaxModelBytes = 64 * kMiB;
// Recordings hashed whole: a grid recording is 0.2 MB, an hour of RSI cycles
// (12 ms) about 40 MB.
constexpr std::size_t kMaxRecordingBytes = 256 * kMiB;

// The whole file at `path`, `what` naming its kind for the messages ("cell
// file"). Throws std::runtime_error, one line naming the file: "<path>: cannot
// open file (...)", "<path>: is a directory, not a <what>", "<path>: cannot read
// (...)", or "<path>: larger than <cap> MiB: not a <what>", the last before
// reading a regular file and, for a pipe, after at most the cap and one chunk.
inline std::string read_file(const std::string& path, std::size_t max_bytes, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw std::runtime_error(path + ": is a directory, not a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file (" + std::strerror(errno) + ")");
  const std::runtime_error too_big(path + ": larger than " + std::to_string(max_bytes / kMiB) + " MiB: not a " + what);
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes) throw too_big;
  std::string text;
  char chunk[64 * 1024];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    const auto got = static_cast<std::size_t>(in.gcount());
    if (text.size() + got > max_bytes) throw too_big;
    text.append(chunk, got);
  }
  if (in.bad()) throw std::runtime_error(path + ": cannot read (" + std::strerror(errno) + ")");
  return text;
}

}  // namespace twin::core
