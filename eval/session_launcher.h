#pragma once

#include <sys/types.h>

#include <string>

namespace aurora::eval {

// A session of procman/sim.pmd started through procman/aurora-launch, with this
// executable's folder as AURORA_BIN. Its run folder `out_dir`/run (must not exist) holds the
// session's lcm-logger log, one log per command and a copy of the configs; the launcher's
// own output goes to `out_dir`/launcher.log.
class SessionLauncher {
 public:
  // Starts `script` with the configs in `config_dir` on `lcm_url`.
  // @throws std::runtime_error when it cannot be started.
  SessionLauncher(const std::string& script, const std::string& out_dir,
                  const std::string& config_dir, const std::string& lcm_url);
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

bool PathExists(const std::string& path);

// A multicast URL of its own for one run, on loopback (ttl=0), port from the pid.
std::string PrivateLcmUrl();

}  // namespace aurora::eval
