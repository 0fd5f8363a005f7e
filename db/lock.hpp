// One writer per database: an advisory flock on "<db>.lock", released by the
// kernel when the holder exits, even by SIGKILL. Readers (status, query, plan)
// do not take it; SQLite's WAL lets them read while a run writes.
#pragma once

#include <optional>
#include <string>

namespace chromasweep::db {

class WriterLock {
public:
    // Takes the lock without waiting; nullopt if another process holds it.
    static std::optional<WriterLock> try_acquire(const std::string& db_path, const std::string& what);
    // Waits for the lock.
    static WriterLock acquire(const std::string& db_path, const std::string& what);
    // "pid 1234, submit colour-tables, since 2026-12-13T03:12:01Z" from the lock file.
    static std::string holder(const std::string& db_path);

    WriterLock(WriterLock&& other) noexcept;
    WriterLock& operator=(WriterLock&&) = delete;
    WriterLock(const WriterLock&) = delete;
    ~WriterLock();

private:
    WriterLock(int fd, const std::string& what);
    int fd_ = -1;
};

}  // namespace chromasweep::db
