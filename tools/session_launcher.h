#pragma once

#include <sys/types.h>

#include <map>
#include <string>

namespace aurora::tools {

// A procman session started through procman/aurora-launch (its run folder holds the
// session's lcm-logger log, one log per command and a copy of the configs).
class SessionLauncher {
 public:
  // Starts `script` of `pmd` with the run folder `run_dir` (must not exist) and the given
  // --var values; the launcher's own output goes to `launcher_log`.
  // @throws std::runtime_error when it cannot be started.
  SessionLauncher(const std::string& pmd, const std::string& script, const std::string& run_dir,
                  const std::map<std::string, std::string>& vars, const std::string& launcher_log);
  ~SessionLauncher();  // stops the session if still running

  // False once the launcher has exited (then exit_status() is its status).
  bool Running();
  // SIGINT (reverse stop order, the logger last) and wait; returns the exit status.
  int Stop();
  int exit_status() const { return exit_status_; }

 private:
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

// The folder of the running executable (where the other aurora-* binaries are).
std::string ExecutableDir();

// A multicast URL of its own for one run, on loopback (ttl=0), port from the pid.
std::string PrivateLcmUrl();

}  // namespace aurora::tools
