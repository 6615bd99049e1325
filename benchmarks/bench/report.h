// The files `pathlab bench` writes (report.cpp).
#pragma once

#include <string>

#include "results.h"

namespace pathlab::bench {

std::string bench_csv(const BenchOptions& o, const BenchResults& res);
std::string bench_md(const BenchOptions& o, const BenchResults& res);

}  // namespace pathlab::bench
