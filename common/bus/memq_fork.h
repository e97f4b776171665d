#pragma once

#include <string>

namespace aurora::bus {

// A forked child of a process on a memq:// bus gets a bus of its own.
//
// LCM's memq provider keeps its queue in the process's memory (fork copies it) and wakes
// readers through a pipe, lcm::LCM::getFileno() its read end: in LCM 1.3.1's memq.c a byte
// is in it while the queue is not empty (publish writes one into an empty queue, handle
// reads one and writes it back while messages are left). After fork() parent and child
// share that pipe, so either one's handle() eats the other's wake-up. Called in the child,
// this puts a new pipe of its own behind the same two descriptors, holding as many bytes as
// the shared one holds now (counted, not read: they are the parent's), so the child's copy
// of the queue and its pipe agree again. It knows memq's internals: memq_fork.cc refuses to
// compile against an LCM other than 1.3.
//
// `lcm_fd`: the child's lcm::LCM::getFileno() of the memq instance. False, with `error`
// saying why, when the pipe's write end cannot be found or replaced.
bool GiveForkedChildItsOwnMemqPipe(int lcm_fd, std::string* error);

}  // namespace aurora::bus
