// Running a batch system's command (sbatch, squeue, scancel, scontrol):
// its arguments as a list, never through a shell, its output captured.
// Thread-safety: functions of their arguments.
#pragma once

#include <string>
#include <vector>

namespace chromasweep::scaleout {

struct CommandResult {
    int status = -1;  // the exit status; 127: not found; 128 + n: killed by signal n
    std::string out, err;
};

// Runs argv[0] (looked up in PATH) with the rest as its arguments.
CommandResult run_command(const std::vector<std::string>& argv);

// Whether a program is in PATH.
bool have_program(const std::string& name);

}  // namespace chromasweep::scaleout
