#include "hexapilot/udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace hexapilot {

namespace {

std::runtime_error socket_error(const std::string& what, const UdpAddress& a) {
  return std::runtime_error(what + " " + a.str() + ": " + std::strerror(errno));
}

sockaddr_in to_sockaddr(const UdpAddress& a) {
  sockaddr_in s{};
  s.sin_family = AF_INET;
  s.sin_addr.s_addr = a.host;
  s.sin_port = htons(a.port);
  return s;
}

}  // namespace

UdpAddress UdpAddress::parse(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos)
    throw std::invalid_argument("address '" + text + "' must be HOST:PORT (for example 127.0.0.1:5500)");
  std::string host = text.substr(0, colon);
  const std::string port = text.substr(colon + 1);
  if (host == "localhost") host = "127.0.0.1";
  UdpAddress a;
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1)
    throw std::invalid_argument("address '" + text + "': host '" + host +
                                "' is not an IPv4 address (dotted, or localhost)");
  a.host = addr.s_addr;
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port) > 65535)
    throw std::invalid_argument("address '" + text + "': port '" + port + "' is not a number in 0..65535");
  a.port = static_cast<uint16_t>(std::stoi(port));
  return a;
}

std::string UdpAddress::str() const {
  char buf[INET_ADDRSTRLEN] = {0};
  in_addr addr{};
  addr.s_addr = host;
  inet_ntop(AF_INET, &addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(port);
}

int64_t realtime_ns() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

UdpReceiver::UdpReceiver(const UdpAddress& address, int buffer_bytes) {
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw socket_error("cannot open a UDP socket for", address);
  const int on = 1;
  setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  const sockaddr_in s = to_sockaddr(address);
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&s), sizeof s) != 0) {
    const std::runtime_error e = socket_error("cannot listen on", address);
    close(fd_);
    throw e;
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

UdpReceiver::~UdpReceiver() {
  if (fd_ >= 0) close(fd_);
}

UdpStatus UdpReceiver::receive(Datagram& out) {
  sockaddr_in from{};
  iovec iov{out.data, Datagram::kCapacity};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t))];
  msghdr msg{};
  msg.msg_name = &from;
  msg.msg_namelen = sizeof from;
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  // MSG_TRUNC: the return value is the datagram's real length, so an oversized one is refused.
  const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return UdpStatus::empty;
    errno_ = errno;
    return UdpStatus::error;
  }
  out.size = static_cast<std::size_t>(n);
  out.arrival_ns = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      out.arrival_ns = int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::memcpy(&dropped_, CMSG_DATA(c), sizeof dropped_);
    }
  }
  out.from_host = from.sin_addr.s_addr;
  out.from_port = ntohs(from.sin_port);
  return UdpStatus::ok;
}

UdpSender::UdpSender(const UdpAddress& to) {
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw socket_error("cannot open a UDP socket to", to);
  const sockaddr_in s = to_sockaddr(to);
  if (connect(fd_, reinterpret_cast<const sockaddr*>(&s), sizeof s) != 0) {
    const std::runtime_error e = socket_error("cannot send to", to);
    close(fd_);
    throw e;
  }
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) close(fd_);
}

bool UdpSender::send(const uint8_t* data, std::size_t size) {
  const ssize_t n = ::send(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(size)) {
    ++sent_;
    return true;
  }
  ++failed_;
  return false;
}

}  // namespace hexapilot
