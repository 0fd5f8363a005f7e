#include "db/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace chromasweep::db {
namespace {

const char* kind_of(mode_t m) {
    if (S_ISDIR(m)) return "a directory";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISFIFO(m)) return "a FIFO";
    if (S_ISSOCK(m)) return "a socket";
    return "not a regular file";
}

int open_locked_file(const std::string& path) {
    check_database_path(path);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open database '" + path + "' to lock it: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {  // it changed between the check and the open
        ::close(fd);
        throw std::runtime_error("database '" + path + "' is not a regular file");
    }
    return fd;
}

}  // namespace

void check_database_path(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        if (errno == ENOENT) return;
        throw std::runtime_error("database '" + path + "': " + std::strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) throw std::runtime_error("database '" + path + "' is " + kind_of(st.st_mode) + ", not a file; a database is a file");
}

std::optional<WriterLock> WriterLock::try_acquire(const std::string& db_path) {
    const int fd = open_locked_file(db_path);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int e = errno;
        ::close(fd);
        if (e == EWOULDBLOCK) return std::nullopt;
        throw std::runtime_error("cannot lock database '" + db_path + "': " + std::strerror(e));
    }
    return WriterLock(fd);
}

WriterLock WriterLock::acquire(const std::string& db_path) {
    const int fd = open_locked_file(db_path);
    while (::flock(fd, LOCK_EX) != 0) {
        if (errno != EINTR) {
            const int e = errno;
            ::close(fd);
            throw std::runtime_error("cannot lock database '" + db_path + "': " + std::strerror(e));
        }
    }
    return WriterLock(fd);
}

std::string WriterLock::holder(const std::string& db_path) {
    struct stat st {};
    if (::stat(db_path.c_str(), &st) != 0) return "another process";
    char id[64];
    std::snprintf(id, sizeof id, "%02x:%02x:%llu", major(st.st_dev), minor(st.st_dev), static_cast<unsigned long long>(st.st_ino));
    // /proc/locks: "1: FLOCK  ADVISORY  WRITE 12345 fe:00:10953767 0 EOF"
    std::ifstream locks("/proc/locks");
    for (std::string line; std::getline(locks, line);) {
        std::istringstream in(line);
        std::string n, kind, advisory, mode, pid, file;
        if (!(in >> n >> kind >> advisory >> mode >> pid >> file)) continue;
        if (kind != "FLOCK" || mode != "WRITE" || file != id) continue;
        std::ifstream cmdline("/proc/" + pid + "/cmdline", std::ios::binary);
        std::string cmd((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
        for (char& c : cmd)
            if (c == '\0') c = ' ';
        while (!cmd.empty() && cmd.back() == ' ') cmd.pop_back();
        if (cmd.size() > 200) cmd = cmd.substr(0, 197) + "...";
        return "pid " + pid + (cmd.empty() ? std::string() : " (" + cmd + ")");
    }
    return "another process";
}

WriterLock::WriterLock(WriterLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

WriterLock::~WriterLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

}  // namespace chromasweep::db
