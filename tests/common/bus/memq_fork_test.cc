#include "common/bus/memq_fork.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <thread>

namespace aurora::bus {
namespace {

int Pending(int fd) {
  int n = -1;
  if (ioctl(fd, FIONREAD, &n) != 0) return -1;
  return n;
}

struct Counter {
  int messages = 0;
  void On(const lcm::ReceiveBuffer*, const std::string&) { ++messages; }
};

// The child's exit status (-1: it did not end within 10 s and was killed).
int WaitBounded(pid_t child) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  int status = 0;
  while (waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Three messages queued on a memq bus, then fork: the child takes a pipe of its own and
// handles its copy of the three; the parent's wake-up is still there for its own. (Without
// the new pipe the child's handling reads the shared pipe's byte and the parent's bus never
// wakes for its queue.)
TEST(MemqForkTest, AForkedChildHandlesItsCopyOfTheQueueAndLeavesTheParentsWakeUps) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Counter counter;
  lcm.subscribe("X", &Counter::On, &counter);
  const char byte = 1;
  for (int i = 0; i < 3; ++i) ASSERT_EQ(lcm.publish("X", &byte, 1), 0);
  const int fd = lcm.getFileno();
  const int wake_ups = Pending(fd);  // 1 in LCM 1.3.1: a byte while the queue is not empty
  ASSERT_GT(wake_ups, 0);

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::string why;
    if (!GiveForkedChildItsOwnMemqPipe(fd, &why)) _exit(10);
    if (Pending(fd) != wake_ups) _exit(11);
    for (int i = 0; i < 3; ++i) {
      if (lcm.handleTimeout(1000) <= 0) _exit(12);
    }
    _exit(counter.messages == 3 && Pending(fd) == 0 ? 0 : 13);
  }
  EXPECT_EQ(WaitBounded(child), 0) << "10: refused, 11: pipe not refilled, 12: no wake-up, "
                                      "13: wrong count";
  EXPECT_EQ(Pending(fd), wake_ups) << "the child ate the parent's wake-up";
  for (int i = 0; i < 3; ++i) EXPECT_GT(lcm.handleTimeout(1000), 0);
  EXPECT_EQ(counter.messages, 3);
}

TEST(MemqForkTest, ADescriptorThatIsNoMemqPipeIsRefusedNamingIt) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  close(fds[1]);  // a pipe without a write end
  std::string why;
  EXPECT_FALSE(GiveForkedChildItsOwnMemqPipe(fds[0], &why));
  EXPECT_NE(why.find("fd " + std::to_string(fds[0])), std::string::npos) << why;
  close(fds[0]);
  why.clear();
  EXPECT_FALSE(GiveForkedChildItsOwnMemqPipe(STDIN_FILENO + 1000, &why));
  EXPECT_NE(why.find("not a memq notify pipe"), std::string::npos) << why;
}

}  // namespace
}  // namespace aurora::bus
