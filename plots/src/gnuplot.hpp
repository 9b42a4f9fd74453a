// Running gnuplot and reading what it wrote (inside the plots library).
#pragma once

#include <string>

namespace twin::plots {

// What the child writes when gnuplot cannot be started (exit 127).
inline constexpr const char* kExecFailed = "twin-plot: exec failed: ";

// A gnuplot single-quoted string: a quote is doubled, and a line break would end
// the command.
std::string gp_string(std::string s);
// Runs gnuplot on `program` (given on its standard input); returns its exit status
// and everything it printed.
int run_gnuplot(const std::string& program, std::string* output);
// The last line gnuplot printed that says something (its errors end with the reason).
std::string last_line(const std::string& text);
// Whether `path` starts as a PNG, and its size.
bool is_png(const std::string& path, int* width, int* height);

}  // namespace twin::plots
