#include "commands.h"

namespace pathlab {
void add_experiment_commands(CLI::App&) {}
}  // namespace pathlab
