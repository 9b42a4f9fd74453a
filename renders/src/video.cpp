// MP4 through the ffmpeg program: raw RGB frames down a pipe, the file renamed into
// place once ffmpeg has finished it.
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "twin/renders/render.hpp"

namespace twin::renders {
namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool is_executable(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

// ffmpeg's log, for its error message: only its tail is read (its progress lines
// end in '\r', so a long render's log is one "line" of any length).
std::string last_line_of(const std::string& file) {
  constexpr std::streamoff kTail = 4096;
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : 0;
  std::string tail(static_cast<size_t>(std::min(size, kTail)), '\0');
  in.seekg(size - static_cast<std::streamoff>(tail.size()));
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  tail.resize(static_cast<size_t>(std::max<std::streamsize>(0, in.gcount())));
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
  const size_t start = tail.find_last_of("\r\n");
  const std::string last = start == std::string::npos ? tail : tail.substr(start + 1);
  return last.empty() ? "no message" : last;
}

// A write into a pipe whose reader has quit raises SIGPIPE, which would end the
// whole program without a word: block it on this thread while writing, take the
// EPIPE error instead, and discard the signal it left pending.
class SigpipeBlocked {
 public:
  SigpipeBlocked() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    already_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeBlocked() {
    if (!already_pending_) {
      sigset_t pending;
      sigpending(&pending);
      if (sigismember(&pending, SIGPIPE) == 1) {
        const timespec zero{0, 0};
        sigtimedwait(&pipe_, nullptr, &zero);
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }

 private:
  sigset_t pipe_, old_;
  bool already_pending_ = false;
};

}  // namespace

std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return is_executable(name) ? name : std::string();
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t begin = 0;
  while (begin <= dirs.size()) {
    std::size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = end > begin ? dirs.substr(begin, end - begin) : ".";
    const std::string candidate = dir + "/" + name;
    if (is_executable(candidate)) return candidate;
    begin = end + 1;
  }
  return {};
}

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, double fps, const std::string& ffmpeg)
    : path_(path), temp_(path + ".tmp"), log_(path + ".log.tmp"), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw std::invalid_argument(path + ": an MP4 needs an even width and height, got " + std::to_string(width) +
                                "x" + std::to_string(height));
  if (!(fps > 0)) throw std::invalid_argument(path + ": the frame rate must be > 0");
  const std::string program = find_program(ffmpeg);
  if (program.empty())
    throw std::runtime_error(path + ": cannot make the MP4: the ffmpeg program is not installed (Debian package ffmpeg)");
  // Fail here, with the file's name, rather than as an ffmpeg message later.
  if (std::filesystem::is_directory(path)) throw std::runtime_error(path + ": cannot write (a folder is in the way)");
  {
    std::FILE* probe = std::fopen(temp_.c_str(), "wb");
    if (!probe) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
    std::fclose(probe);
  }
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", fps);
  const std::string command = shell_quote(program) + " -hide_banner -loglevel error -nostats" +
                              " -f rawvideo -pix_fmt rgb24 -s " + std::to_string(width) + "x" +
                              std::to_string(height) + " -r " + rate + " -i - -an -pix_fmt yuv420p" +
                              " -movflags +faststart -f mp4 -y " + shell_quote(temp_) + " 2> " + shell_quote(log_);
  pipe_ = ::popen(command.c_str(), "w");
  if (!pipe_) {
    std::remove(temp_.c_str());
    throw std::runtime_error(path + ": cannot start ffmpeg (" + std::strerror(errno) + ")");
  }
}

Mp4Writer::~Mp4Writer() { abort_quietly(); }

void Mp4Writer::abort_quietly() {
  if (pipe_) {
    SigpipeBlocked blocked;
    ::pclose(pipe_);
    pipe_ = nullptr;
  }
  std::remove(temp_.c_str());
  std::remove(log_.c_str());
}

void Mp4Writer::add(const Image& image) {
  if (!pipe_) throw std::logic_error(path_ + ": the MP4 is already finished");
  if (image.width != width_ || image.height != height_)
    throw std::invalid_argument(path_ + ": a frame of " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " in a video of " + std::to_string(width_) + "x" +
                                std::to_string(height_));
  bool ok;
  {
    SigpipeBlocked blocked;
    ok = std::fwrite(image.rgb.data(), 1, image.rgb.size(), pipe_) == image.rgb.size();
  }
  if (!ok) {
    const std::string why = last_line_of(log_);
    abort_quietly();
    throw std::runtime_error(path_ + ": ffmpeg stopped taking frames (" + why + ")");
  }
  ++frames_;
}

void Mp4Writer::finish() {
  if (!pipe_) throw std::logic_error(path_ + ": the MP4 is already finished");
  if (frames_ == 0) {
    abort_quietly();
    throw std::runtime_error(path_ + ": no frames to make an MP4 of");
  }
  int status;
  {
    SigpipeBlocked blocked;
    status = ::pclose(pipe_);
  }
  pipe_ = nullptr;
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string why = last_line_of(log_);
    abort_quietly();
    throw std::runtime_error(path_ + ": ffmpeg failed (" + why + ")");
  }
  std::error_code ec;
  if (std::filesystem::file_size(temp_, ec) == 0 || ec) {
    abort_quietly();
    throw std::runtime_error(path_ + ": ffmpeg wrote nothing");
  }
  std::filesystem::rename(temp_, path_, ec);
  if (ec) {
    abort_quietly();
    throw std::runtime_error(path_ + ": cannot rename the finished MP4 into place (" + ec.message() + ")");
  }
  std::remove(log_.c_str());
}

}  // namespace twin::renders
