// Run-status prefixes: a fix that stops a run for a status the runner reports starts its message with one.
//
// The runner (jamrod/run/runner.py, _classify) reads a failed run's status from the prefix of its
// LIGGGHTS error line, "ERROR: jamrod-status: <status> <message>", and from nothing else; a
// message without a prefix is status failed. The prefixes are string literals so they join a
// message's format string: snprintf(msg, n, JAMROD_STATUS_REFUSED "%s: time step ...", ...).
#ifndef JAMROD_RUN_STATUS_H
#define JAMROD_RUN_STATUS_H

// The time step is above a fix's stability limit: the run is refused before its first step.
#define JAMROD_STATUS_REFUSED "jamrod-status: refused "
// The run blew up (non-finite state, runaway kinetic energy, deep overlap).
#define JAMROD_STATUS_UNSTABLE "jamrod-status: unstable "
// The run cannot go on for another reason (an atom the fix needs is gone).
#define JAMROD_STATUS_FAILED "jamrod-status: failed "
// Not an error: fix settle/stop found the run settled (a log line of its own, the run goes on or ends
// cleanly at that step); the runner's status stays ok.
#define JAMROD_STATUS_SETTLED "jamrod-status: settled "

#endif
