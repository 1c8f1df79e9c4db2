#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "hw/transport.h"

namespace rolab::hw {

namespace {

std::int64_t steadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// Errors that mean "the device went away" rather than "try again".
bool gone(int err) { return err == EIO || err == ENODEV || err == ENXIO || err == EBADF || err == EPIPE; }

}  // namespace

unsigned serialSpeed(int baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    case 4000000: return B4000000;
    default: break;
  }
  throw TransportError("unsupported baud rate " + std::to_string(baud) +
                       " (expected a standard rate: 1200 2400 4800 9600 19200 38400 57600 115200 230400 460800 "
                       "500000 921600 1000000 2000000 3000000 4000000)");
}

SerialPort::SerialPort(std::filesystem::path path, const SerialConfig& config)
    : path_(std::move(path)), config_(config), t0_ns_(steadyNs()) {
  (void)serialSpeed(config_.baud);  // validate before touching the device
  if (config_.reopen_initial_ms < 1 || config_.reopen_max_ms < config_.reopen_initial_ms)
    throw TransportError("serial reopen backoff: expected 1 <= initial <= max milliseconds");
  std::string error;
  if (!tryOpen(&error)) throw TransportError(path_.string() + ": " + error);
  backoff_ms_ = config_.reopen_initial_ms;
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

std::int64_t SerialPort::nowUs() const { return (steadyNs() - t0_ns_) / 1000; }

bool SerialPort::tryOpen(std::string* error) {
  const int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    *error = std::string("cannot open: ") + std::strerror(errno);
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    *error = std::string("not a serial device (tcgetattr: ") + std::strerror(errno) + ")";
    ::close(fd);
    return false;
  }
  ::cfmakeraw(&tio);  // no echo, no canonical mode, no CR/LF mapping, 8 bits
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // Non-blocking reads return what is there; the waiting is done by poll() with the caller's timeout.
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = serialSpeed(config_.baud);
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    *error = std::string("cannot configure (tcsetattr: ") + std::strerror(errno) + ")";
    ::close(fd);
    return false;
  }
  fd_ = fd;
  return true;
}

void SerialPort::lost() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ++disconnects_;
  backoff_ms_ = config_.reopen_initial_ms;
  next_reopen_us_ = nowUs() + 1000LL * backoff_ms_;
}

ReadResult SerialPort::read(std::span<std::uint8_t> buf, int timeout_ms) {
  ReadResult r;
  if (fd_ < 0) {
    const std::int64_t now = nowUs();
    if (now >= next_reopen_us_) {
      std::string error;
      if (tryOpen(&error)) {
        ++reopens_;
        backoff_ms_ = config_.reopen_initial_ms;
      } else {
        backoff_ms_ = std::min(2 * backoff_ms_, config_.reopen_max_ms);
        next_reopen_us_ = now + 1000LL * backoff_ms_;
      }
    }
    if (fd_ < 0) {
      const std::int64_t wait_us = std::clamp<std::int64_t>(next_reopen_us_ - nowUs(), 0, 1000LL * timeout_ms);
      std::this_thread::sleep_for(std::chrono::microseconds(wait_us));
      r.t_us = last_t_us_ = std::max(last_t_us_, nowUs());
      return r;
    }
  }
  pollfd p{fd_, POLLIN, 0};
  const int pr = ::poll(&p, 1, std::max(timeout_ms, 0));
  if (pr > 0 && (p.revents & POLLIN)) {
    const ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n > 0) {
      r.status = ReadResult::Status::kData;
      r.size = static_cast<std::size_t>(n);
    } else if (n == 0 || gone(errno)) {
      lost();  // end of file on a tty: the other side hung up
    }
  } else if (pr > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL))) {
    lost();
  }
  r.t_us = last_t_us_ = std::max(last_t_us_, nowUs());
  return r;
}

std::int64_t SerialPort::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (fd_ >= 0 && done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, 100) <= 0) break;  // the device does not drain: give up on this command
    } else {
      lost();
    }
  }
  return last_t_us_ = std::max(last_t_us_, nowUs());
}

std::vector<std::string> SerialPort::diagnostics() const {
  std::vector<std::string> d;
  if (disconnects_ > 0)
    d.push_back(path_.string() + ": device went away " + std::to_string(disconnects_) + " time(s), reopened " +
                std::to_string(reopens_) + " time(s)");
  return d;
}

std::string SerialPort::describe() const { return "serial " + path_.string() + " " + std::to_string(config_.baud) + " 8N1"; }

}  // namespace rolab::hw
