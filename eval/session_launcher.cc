#include "eval/session_launcher.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>
#include <vector>

namespace aurora::eval {

SessionLauncher::SessionLauncher(const std::string& script, const std::string& out_dir,
                                 const std::string& config_dir, const std::string& lcm_url) {
  const std::string procman = AURORA_PROCMAN_DIR;
  const std::string launcher_log = out_dir + "/launcher.log";
  std::vector<std::string> args = {"python3",
                                   procman + "/aurora-launch",
                                   procman + "/sim.pmd",
                                   "--script",
                                   script,
                                   "--run-dir",
                                   out_dir + "/run",
                                   "--quiet",
                                   "--var",
                                   "AURORA_BIN=" + ExecutableDir(),
                                   "--var",
                                   "AURORA_CONFIG_DIR=" + config_dir,
                                   "--var",
                                   "AURORA_LCM_URL=" + lcm_url};
  const int log_fd = open(launcher_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (log_fd < 0) throw std::runtime_error(launcher_log + ": cannot write the launcher's log");
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("cannot fork the session launcher");
  if (pid_ == 0) {
    dup2(log_fd, 1);
    dup2(log_fd, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  close(log_fd);
}

SessionLauncher::~SessionLauncher() {
  if (pid_ > 0 && exit_status_ < 0) Stop();
}

bool SessionLauncher::Running() {
  if (exit_status_ >= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

int SessionLauncher::Stop() {
  if (!Running()) return exit_status_;
  kill(pid_, SIGINT);
  int status = 0;
  waitpid(pid_, &status, 0);
  exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return exit_status_;
}

bool PathExists(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0;
}

std::string ExecutableDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  std::string path(buf, static_cast<size_t>(n));
  return path.substr(0, path.rfind('/'));
}

std::string PrivateLcmUrl() {
  return "udpm://239.255.76.67:" + std::to_string(20000 + getpid() % 20000) +
         "?ttl=0&recv_buf_size=8388608";
}

}  // namespace aurora::eval
