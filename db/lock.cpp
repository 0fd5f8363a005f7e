#include "db/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "db/store.hpp"

namespace chromasweep::db {
namespace {

std::string lock_path(const std::string& db_path) { return db_path + ".lock"; }

int open_lock(const std::string& db_path) {
    const int fd = ::open(lock_path(db_path).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open lock file '" + lock_path(db_path) + "': " + std::strerror(errno));
    return fd;
}

}  // namespace

WriterLock::WriterLock(int fd, const std::string& what) : fd_(fd) {
    const std::string info = "pid " + std::to_string(::getpid()) + ", " + what + ", since " + now_iso8601() + "\n";
    if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, info.data(), info.size(), 0) < 0) {
        // The holder description is a courtesy; the lock itself is what counts.
    }
}

std::optional<WriterLock> WriterLock::try_acquire(const std::string& db_path, const std::string& what) {
    const int fd = open_lock(db_path);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        ::close(fd);
        if (errno == EWOULDBLOCK) return std::nullopt;
        throw std::runtime_error("cannot lock '" + lock_path(db_path) + "': " + std::strerror(errno));
    }
    return WriterLock(fd, what);
}

WriterLock WriterLock::acquire(const std::string& db_path, const std::string& what) {
    const int fd = open_lock(db_path);
    while (::flock(fd, LOCK_EX) != 0) {
        if (errno != EINTR) {
            ::close(fd);
            throw std::runtime_error("cannot lock '" + lock_path(db_path) + "': " + std::strerror(errno));
        }
    }
    return WriterLock(fd, what);
}

std::string WriterLock::holder(const std::string& db_path) {
    std::ifstream in(lock_path(db_path));
    std::string line;
    std::getline(in, line);
    return line.empty() ? "another process" : line;
}

WriterLock::WriterLock(WriterLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

WriterLock::~WriterLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

}  // namespace chromasweep::db
