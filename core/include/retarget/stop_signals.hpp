// How both front ends take the signals that stop them: SIGINT and SIGTERM go to the front end's
// handler (interrupted system calls restart), and SIGXFSZ is ignored, so that a write past the
// file-size limit fails with EFBIG and is reported like any other write error.
#pragma once

namespace retarget {

void install_stop_signals(void (*handler)(int));

}  // namespace retarget
