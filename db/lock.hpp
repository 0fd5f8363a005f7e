// One writer per database file, whatever name it is given: an advisory
// flock on the database file itself, so a hard link, a symlink and a/../db
// all meet the same lock. The kernel releases it when the holder exits,
// even by SIGKILL. Readers (status, query, plan, report) do not take it;
// SQLite's WAL lets them read while a run writes. Linux keeps flock and
// SQLite's own POSIX locks apart on local filesystems (SQLite never goes on
// a network one).
//
// Take the lock before opening the database and let it go after closing it:
// closing any descriptor of a file drops the process's POSIX locks on it,
// SQLite's included, so the lock's descriptor must outlive every connection.
// Thread-safety: one WriterLock a process and database.
#pragma once

#include <optional>
#include <string>

namespace chromasweep::db {

class WriterLock {
public:
    // Takes the lock without waiting; nullopt if another process holds it.
    // Creates an empty file where there is none (SQLite makes a database of
    // it). Throws std::runtime_error naming the path when it is no regular
    // file (a directory, a device, a FIFO) or cannot be opened.
    static std::optional<WriterLock> try_acquire(const std::string& db_path);
    // Waits for the lock.
    static WriterLock acquire(const std::string& db_path);
    // "pid 1234 (chromasweep submit quick.json --db r.sqlite)", from the
    // kernel's table of locks; "another process" when it cannot be told.
    static std::string holder(const std::string& db_path);

    WriterLock(WriterLock&& other) noexcept;
    WriterLock& operator=(WriterLock&&) = delete;
    WriterLock(const WriterLock&) = delete;
    ~WriterLock();

private:
    explicit WriterLock(int fd) : fd_(fd) {}
    int fd_ = -1;
};

// Throws std::runtime_error naming the path and what it is unless the path
// is a regular file or does not exist (symlinks followed).
void check_database_path(const std::string& path);

}  // namespace chromasweep::db
