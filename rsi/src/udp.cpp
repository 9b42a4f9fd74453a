#include "twin/rsi/udp.hpp"

#include <arpa/inet.h>
#include <time.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace twin::rsi {

Endpoint Endpoint::parse(const std::string& text, const std::string& option) {
  const auto colon = text.rfind(':');
  Endpoint e;
  e.address.sin_family = AF_INET;
  if (colon == std::string::npos || inet_pton(AF_INET, text.substr(0, colon).c_str(), &e.address.sin_addr) != 1)
    throw std::invalid_argument(option + ": expected ADDR:PORT with an IPv4 address, got \"" + text + "\"");
  char* end = nullptr;
  const long port = std::strtol(text.c_str() + colon + 1, &end, 10);
  if (*end != '\0' || port < 0 || port > 65535 || colon + 1 == text.size())
    throw std::invalid_argument(option + ": expected a port 0..65535 in \"" + text + "\"");
  e.address.sin_port = htons(static_cast<uint16_t>(port));
  return e;
}

std::string Endpoint::str() const {
  char ip[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &address.sin_addr, ip, sizeof ip);
  return std::string(ip) + ":" + std::to_string(ntohs(address.sin_port));
}

UdpSocket::UdpSocket(const Endpoint& local) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) throw std::runtime_error("UDP socket: " + std::string(std::strerror(errno)));
  // A flood fills the default buffer (about 200 KiB) in a few ms whenever the
  // owner is not reading (planning, starting up), and the kernel then drops the
  // peer's own datagram with the junk. Ask for more; the kernel grants at most
  // net.core.rmem_max, and receive_buffer_bytes() says what it granted.
  const int wanted = kReceiveBufferBytes;
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &wanted, sizeof wanted);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.address), sizeof local.address) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error(local.str() + ": cannot bind (" + why + ")");
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::send_to(const Endpoint& to, const char* data, size_t length) {
  return ::sendto(fd_, data, length, 0, reinterpret_cast<const sockaddr*>(&to.address), sizeof to.address) ==
         static_cast<ssize_t>(length);
}

long UdpSocket::receive(char* buffer, size_t capacity, Endpoint* from, long timeout_us) {
  pollfd p{fd_, POLLIN, 0};
  timespec wait{timeout_us / 1000000, (timeout_us % 1000000) * 1000};
  const int ready = ::ppoll(&p, 1, timeout_us < 0 ? nullptr : &wait, nullptr);
  if (ready == 0) return kTimeout;
  if (ready < 0) return errno == EINTR ? kTimeout : -1;
  socklen_t len = sizeof from->address;
  // MSG_TRUNC reports a datagram's full length even when it does not fit.
  const ssize_t n = ::recvfrom(fd_, buffer, capacity, MSG_TRUNC, reinterpret_cast<sockaddr*>(&from->address), &len);
  if (n < 0) return -1;
  return static_cast<size_t>(n) > capacity ? static_cast<long>(capacity) + 1 : static_cast<long>(n);
}

int UdpSocket::receive_buffer_bytes() const {
  int granted = 0;
  socklen_t len = sizeof granted;
  return ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &granted, &len) == 0 ? granted : -1;
}

Endpoint UdpSocket::local() const {
  Endpoint e;
  socklen_t len = sizeof e.address;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&e.address), &len);
  return e;
}

}  // namespace twin::rsi
