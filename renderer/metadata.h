// What every result records about where it came from: git revision, renderer version, machine.
#pragma once

#include <nlohmann/json.hpp>

namespace pathlab {
nlohmann::json machine_description();  // host name, CPU model, hardware threads
nlohmann::json provenance();           // git revision, renderer version, machine, UTC time
double peak_resident_mib();            // this process's peak resident set so far (getrusage), MiB
}  // namespace pathlab
