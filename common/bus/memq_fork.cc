#include "common/bus/memq_fork.h"

#include <fcntl.h>
#include <lcm/lcm.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>

static_assert(LCM_MAJOR_VERSION == 1 && LCM_MINOR_VERSION == 3,
              "GiveForkedChildItsOwnMemqPipe knows LCM 1.3's memq provider (a notify pipe, one "
              "byte per queued message); check memq.c of this LCM version before changing this");

namespace aurora::bus {
namespace {

// The write end of the pipe whose read end is `read_fd`: the fd that is the same pipe and
// open for writing (memq does not expose it).
int WriteEndOf(int read_fd) {
  struct stat r {};
  if (fstat(read_fd, &r) != 0 || !S_ISFIFO(r.st_mode)) return -1;
  for (int fd = 0; fd < 4096; ++fd) {
    struct stat w {};
    if (fd == read_fd || fstat(fd, &w) != 0) continue;
    if (w.st_ino == r.st_ino && w.st_dev == r.st_dev &&
        (fcntl(fd, F_GETFL) & O_ACCMODE) == O_WRONLY)
      return fd;
  }
  return -1;
}

}  // namespace

bool GiveForkedChildItsOwnMemqPipe(int lcm_fd, std::string* error) {
  const int write_fd = WriteEndOf(lcm_fd);
  if (write_fd < 0) {
    *error = "fd " + std::to_string(lcm_fd) + " is not a memq notify pipe with an open write end";
    return false;
  }
  int pending = 0;
  if (ioctl(lcm_fd, FIONREAD, &pending) != 0) {
    *error = "cannot count the bytes in the memq notify pipe (FIONREAD)";
    return false;
  }
  int fresh[2];
  if (pipe(fresh) != 0) {
    *error = "cannot make a new notify pipe";
    return false;
  }
  const bool moved = dup2(fresh[0], lcm_fd) == lcm_fd && dup2(fresh[1], write_fd) == write_fd;
  close(fresh[0]);
  close(fresh[1]);
  if (!moved) {
    *error = "cannot put the new notify pipe behind the memq descriptors (dup2)";
    return false;
  }
  for (int i = 0; i < pending; ++i) {
    if (write(write_fd, "+", 1) != 1) {
      *error = "cannot refill the new notify pipe";
      return false;
    }
  }
  return true;
}

}  // namespace aurora::bus
