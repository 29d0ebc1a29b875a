// Reading and writing files so that nothing but the file asked for is ever
// touched: a regular file (or a new one) is replaced atomically; a terminal,
// /dev/null or a pipe with a reader is written in place (that is what the
// user asked for: /dev/stdout); anything else (a directory, a block device,
// a socket, a pipe without a reader, a write-protected file) is refused with
// a FileError that says why. Reading refuses what is not a regular file, so
// that it never blocks on a pipe.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "qdmp/errors.hpp"

namespace qdmp {

namespace detail {

inline std::string errno_text(int e) { return std::strerror(e); }

// What a non-regular file is, for a message.
inline const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISFIFO(mode)) return "a pipe";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

inline void write_all(int fd, const std::string& text, const std::string& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      throw FileError(path, "cannot be written (" + errno_text(e) + ")", e);
    }
    done += static_cast<std::size_t>(n);
  }
}

// Closes fd on every way out of a scope.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) close(fd);
  }
};

// `text` into an existing terminal, character device or pipe, in place.
inline void write_in_place(const std::string& path, const std::string& text, mode_t mode) {
  FileDescriptor f;
  f.fd = open(path.c_str(), O_WRONLY | O_NOCTTY | (S_ISFIFO(mode) ? O_NONBLOCK : 0));
  if (f.fd < 0) {
    const int e = errno;
    if (e == ENXIO) throw FileError(path, "is a pipe that nothing reads: not written", e);
    throw FileError(path, "cannot be opened for writing (" + errno_text(e) + ")", e);
  }
  if (S_ISFIFO(mode)) fcntl(f.fd, F_SETFL, fcntl(f.fd, F_GETFL) & ~O_NONBLOCK);  // the reader takes it at its pace
  write_all(f.fd, text, path);
}

}  // namespace detail

// Writes `text` to `path` without harm to anything else (see above). A
// symlink is written through to its target (a link loop is refused); a
// regular file is replaced atomically (a temporary file beside it, written
// and synced, renamed over it) and keeps its permission bits; one with
// several hard links is written in place, so that every link sees the new
// text. On failure the target is unchanged and the temporary file removed.
inline void write_file_safely(const std::string& path, const std::string& text) {
  std::string target = path;
  struct stat info;
  if (lstat(path.c_str(), &info) == 0 && S_ISLNK(info.st_mode)) {
    char resolved[PATH_MAX];
    if (realpath(path.c_str(), resolved)) {
      target = resolved;
    } else if (errno == ELOOP) {
      throw FileError(path, "is a symbolic link that loops: not written", ELOOP);
    } else {
      // A dangling link: the file it names is created.
      const ssize_t n = readlink(path.c_str(), resolved, sizeof resolved - 1);
      if (n < 0) throw FileError(path, "cannot follow the link (" + detail::errno_text(errno) + ")", errno);
      resolved[n] = '\0';
      const std::string link_target(resolved);
      const std::size_t slash = path.rfind('/');
      target = link_target[0] == '/' || slash == std::string::npos ? link_target : path.substr(0, slash + 1) + link_target;
    }
  }
  const bool exists = stat(target.c_str(), &info) == 0;
  if (exists) {
    if (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode)) return detail::write_in_place(target, text, info.st_mode);
    if (!S_ISREG(info.st_mode))
      throw FileError(path, std::string("is ") + detail::file_kind(info.st_mode) + ": not written over", EINVAL);
    if (!(info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)))
      throw FileError(path, "is write-protected: not written over", EACCES);
    if (info.st_nlink > 1) {
      detail::FileDescriptor f;
      f.fd = open(target.c_str(), O_WRONLY | O_TRUNC | O_NOCTTY);
      if (f.fd < 0) throw FileError(path, "cannot be opened for writing (" + detail::errno_text(errno) + ")", errno);
      detail::write_all(f.fd, text, path);
      if (fsync(f.fd) != 0) throw FileError(path, "cannot be synced (" + detail::errno_text(errno) + ")", errno);
      return;
    }
  }
  const std::size_t slash = target.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : target.substr(0, slash == 0 ? 1 : slash);
  std::string temp = folder + "/.qdmp-XXXXXX";
  const int fd = mkstemp(&temp[0]);
  if (fd < 0) throw FileError(path, "cannot create a file beside it (" + detail::errno_text(errno) + ")", errno);
  auto give_up = [&](const std::string& what, int e) {
    close(fd);
    unlink(temp.c_str());
    throw FileError(path, what + " (" + detail::errno_text(e) + ")", e);
  };
  mode_t mode;
  if (exists) {
    mode = info.st_mode & 07777;
  } else {
    const mode_t mask = umask(0);
    umask(mask);
    mode = 0666 & ~mask;
  }
  if (fchmod(fd, mode) != 0) give_up("cannot set the permissions", errno);
  try {
    detail::write_all(fd, text, path);
  } catch (const FileError& e) {
    give_up("cannot be written", e.error_number());
  }
  if (fsync(fd) != 0) give_up("cannot be synced", errno);
  if (close(fd) != 0) {
    const int e = errno;
    unlink(temp.c_str());
    throw FileError(path, "cannot be written (" + detail::errno_text(e) + ")", e);
  }
  if (rename(temp.c_str(), target.c_str()) != 0) {
    const int e = errno;
    unlink(temp.c_str());
    throw FileError(path, "cannot be replaced (" + detail::errno_text(e) + ")", e);
  }
}

// Throws the FileError write_file_safely would throw for `path`, as far as
// it can be told before writing (a pipe's reader cannot): for a program
// that writes a file at the end of a long run, such as qdmp-rt's log.
inline void check_writable(const std::string& path) {
  struct stat info;
  if (stat(path.c_str(), &info) == 0) {
    if (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode)) return;
    if (!S_ISREG(info.st_mode))
      throw FileError(path, std::string("is ") + detail::file_kind(info.st_mode) + ": not written over", EINVAL);
    if (!(info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)))
      throw FileError(path, "is write-protected: not written over", EACCES);
    return;
  }
  if (errno == ELOOP) throw FileError(path, "is a symbolic link that loops: not written", ELOOP);
  const std::size_t slash = path.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : path.substr(0, slash == 0 ? 1 : slash);
  if (access(folder.c_str(), W_OK) != 0)
    throw FileError(path, "cannot be written (its folder " + folder + ": " + detail::errno_text(errno) + ")", errno);
}

// The text of the regular file at `path`, of at most max_bytes (larger:
// InvalidArgument); anything else is refused without waiting on it.
inline std::string read_regular_file(const std::string& path, std::int64_t max_bytes, const char* what) {
  detail::FileDescriptor f;
  f.fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY);
  if (f.fd < 0) throw FileError(path, "cannot be read (" + detail::errno_text(errno) + ")", errno);
  struct stat info;
  if (fstat(f.fd, &info) != 0) throw FileError(path, "cannot be read (" + detail::errno_text(errno) + ")", errno);
  if (!S_ISREG(info.st_mode))
    throw FileError(path, std::string("is ") + detail::file_kind(info.st_mode) + ", not a regular file: not read",
                    EINVAL);
  if (info.st_size > max_bytes)
    throw InvalidArgument(path, "is larger than " + std::to_string(max_bytes) + " bytes: not " + what);
  std::string text(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = read(f.fd, &text[done], text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw FileError(path, "could not be read to its end (" + detail::errno_text(errno) + ")", errno);
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  if (done != text.size()) throw FileError(path, "could not be read to its end (it shrank while read)");
  return text;
}

}  // namespace qdmp
