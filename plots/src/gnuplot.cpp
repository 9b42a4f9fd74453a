#include "gnuplot.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace twin::plots {
namespace {

// The child's side: gnuplot with the pipes as its standard streams.
[[noreturn]] void exec_gnuplot(const int to_child[2], const int from_child[2]) {
  dup2(to_child[0], 0);
  dup2(from_child[1], 1);
  dup2(from_child[1], 2);
  close(to_child[0]);
  close(to_child[1]);
  close(from_child[0]);
  close(from_child[1]);
  char* const argv[] = {const_cast<char*>("gnuplot"), nullptr};
  execvp("gnuplot", argv);
  const std::string why = std::string(kExecFailed) + std::strerror(errno) + "\n";
  if (write(2, why.data(), why.size()) < 0) _exit(127);
  _exit(127);
}

}  // namespace

std::string gp_string(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

int run_gnuplot(const std::string& program, std::string* output) {
  int to_child[2], from_child[2];
  if (pipe(to_child) != 0 || pipe(from_child) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) exec_gnuplot(to_child, from_child);
  close(to_child[0]);
  close(from_child[1]);
  // The script is far below a pipe's buffer, so writing it all before reading
  // cannot wait on gnuplot's output. A gnuplot that died early gives EPIPE: its
  // message and status say why, so the write's result is not needed.
  std::signal(SIGPIPE, SIG_IGN);
  for (size_t done = 0; done < program.size();) {
    const ssize_t n = write(to_child[1], program.data() + done, program.size() - done);
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
  close(to_child[1]);
  char buf[4096];
  for (ssize_t n; (n = read(from_child[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    output->append(buf, static_cast<size_t>(n));
  }
  close(from_child[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string last_line(const std::string& text) {
  std::stringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    const size_t b = line.find_first_not_of(" \t^");
    if (b != std::string::npos) last = line.substr(b);
  }
  return last;
}

bool is_png(const std::string& path, int* width, int* height) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[24] = {};
  if (!in.read(reinterpret_cast<char*>(h), sizeof h)) return false;
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(h, signature, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0) return false;
  auto be32 = [&](int at) { return (h[at] << 24) | (h[at + 1] << 16) | (h[at + 2] << 8) | h[at + 3]; };
  *width = be32(16);
  *height = be32(20);
  return true;
}

}  // namespace twin::plots
