#include "slurm.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "fileio.h"
#include "plan.h"
#include "version.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {

// A word for a POSIX shell: single-quoted, with embedded single quotes closed, escaped and reopened.
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Slurm's time formats: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS (each field digits), or
// UNLIMITED / INFINITE.
bool valid_time_limit(const std::string& t) {
  if (t == "UNLIMITED" || t == "INFINITE") return true;
  std::string rest = t;
  bool with_days = false;
  if (const auto dash = t.find('-'); dash != std::string::npos) {
    if (!all_digits(t.substr(0, dash))) return false;
    rest = t.substr(dash + 1);
    with_days = true;
  }
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (std::size_t colon; (colon = rest.find(':', start)) != std::string::npos; start = colon + 1)
    fields.push_back(rest.substr(start, colon - start));
  fields.push_back(rest.substr(start));
  if (fields.size() > 3) return false;
  return std::all_of(fields.begin(), fields.end(), all_digits) ||
         (with_days && fields.size() == 1 && all_digits(fields[0]));
}

bool valid_partition(const std::string& p) {
  return std::all_of(p.begin(), p.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
           c == ',' || c == '-';
  });
}

void validate(const SlurmOptions& o) {
  if (!o.time_limit.empty() && !valid_time_limit(o.time_limit))
    throw ConfigError("pathlab slurm: --time " + o.time_limit +
                      ": expected a Slurm time limit (MINUTES, HH:MM:SS or D-HH:MM:SS)");
  if (!o.partition.empty() && !valid_partition(o.partition))
    throw ConfigError("pathlab slurm: --partition " + o.partition +
                      ": expected a partition name (letters, digits, _ . , -)");
  if (o.cpus < 1 || o.reference_cpus < 1) throw ConfigError("pathlab slurm: --cpus: expected at least 1");
  if (o.max_array_size < 1) throw ConfigError("pathlab slurm: --max-array-size: expected at least 1");
}

struct ArrayScript {
  std::string name;  // file stem
  std::string job_name;
  std::size_t first_job = 0, tasks = 0;
  int cpus = 1;
  std::optional<std::size_t>
      reference;  // run arrays: the reference job (= task of the reference array) all its tasks need
};

std::string sbatch_script(const ExperimentConfig& c, const SlurmOptions& o, const fs::path& log_dir,
                          const std::string& job_name, int cpus, const std::string& array, const std::string& comment,
                          const std::string& command) {
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "#SBATCH --job-name=" << job_name << "\n";
  if (!array.empty()) s << "#SBATCH --array=" << array << "\n";
  s << "#SBATCH --cpus-per-task=" << cpus << "\n";
  s << "#SBATCH --ntasks=1\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time_limit.empty()) s << "#SBATCH --time=" << o.time_limit << "\n";
  s << "#SBATCH --output=" << (log_dir / (array.empty() ? "%x-%j.out" : "%x-%A_%a.out")).string() << "\n";
  s << "# Written by `pathlab slurm` (pathlab " << kRendererVersion << ", revision " << git_revision() << ") for\n";
  s << "# " << fs::absolute(c.file).lexically_normal().string() << ": " << comment << "\n";
  s << "set -euo pipefail\n";
  s << command << "\n";
  return s.str();
}

// The sbatch arrays: the reference array (if any), then the run arrays.
std::vector<ArrayScript> array_scripts(const ExperimentConfig& c, const ExperimentPlan& plan, const SlurmOptions& o) {
  std::vector<ArrayScript> arrays;
  if (plan.reference_jobs > 0)
    arrays.push_back(
        {"references", "pathlab-" + c.name + "-references", 0, plan.reference_jobs, o.reference_cpus, std::nullopt});
  const std::size_t first_run_array = arrays.size();
  // Run arrays: contiguous runs that need the same reference (the plan nests runs inside scenes), at most
  // max_array_size tasks each, so a scene's runs start as soon as its own reference is done.
  for (std::size_t first = plan.reference_jobs; first < plan.jobs.size();) {
    const std::optional<std::size_t> needs = plan.jobs[first].needs;
    std::size_t end = first + 1;
    while (end < plan.jobs.size() && end - first < o.max_array_size && plan.jobs[end].needs == needs) ++end;
    arrays.push_back({"runs-" + std::to_string(arrays.size() - first_run_array), "pathlab-" + c.name + "-runs", first,
                      end - first, o.cpus, needs});
    first = end;
  }
  return arrays;
}

// submit.sh: the dependency chain. sbatch --parsable prints "jobid" or "jobid;cluster".
std::string submit_script(const fs::path& config, const ExperimentPlan& plan, const fs::path& dir,
                          const std::vector<ArrayScript>& arrays, std::size_t first_run_array) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by `pathlab slurm`: submits the sweep of " << config.string() << "\n"
    << "# (" << plan.reference_jobs << " reference jobs, " << plan.run_jobs() << " run jobs, then the merge).\n"
    << "set -euo pipefail\n"
    << "cd " << shell_quote(dir.string()) << "\n"
    << "submit() { local id; id=$(sbatch --parsable \"$@\"); echo \"${id%%;*}\"; }\n"
    << ": > submitted.txt\n";
  // A run array waits for its one reference task (afterok:JOBID_TASK), not the whole reference array.
  std::string run_ids;
  if (plan.reference_jobs > 0) {
    s << "refs=$(submit references.sbatch)\n"
      << "echo \"references $refs\" | tee -a submitted.txt\n";
  }
  for (std::size_t k = 0; first_run_array + k < arrays.size(); ++k) {
    const ArrayScript& a = arrays[first_run_array + k];
    s << "runs" << k << "=$(submit "
      << (a.reference ? "--dependency=afterok:${refs}_" + std::to_string(*a.reference) + " --kill-on-invalid-dep=yes "
                      : "")
      << "runs-" << k << ".sbatch)\n"
      << "echo \"runs $runs" << k << "\" | tee -a submitted.txt\n";
    run_ids += ":$runs" + std::to_string(k);
  }
  s << "merge=$(submit " << (run_ids.empty() ? "" : "--dependency=afterok" + run_ids + " --kill-on-invalid-dep=yes ")
    << "merge.sbatch)\n"
    << "echo \"merge $merge\" | tee -a submitted.txt\n";
  return s.str();
}

}  // namespace

SlurmScripts write_slurm_scripts(const ExperimentConfig& c, const ExperimentPlan& plan, const SlurmOptions& o) {
  validate(o);
  const fs::path out = fs::absolute(o.out_dir).lexically_normal();
  const fs::path cache = fs::absolute(o.cache_dir).lexically_normal();
  const fs::path config = fs::absolute(c.file).lexically_normal();
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  write_plan(c, plan, out);
  SlurmScripts result;
  result.dir = out / "slurm";
  const fs::path logs = result.dir / "logs";
  ensure_writable_directory(logs);
  ensure_writable_directory(cache);

  const std::string job_command = "exec " + shell_quote(exe) + " experiment " + shell_quote(config.string()) +
                                  " --out " + shell_quote(out.string()) + " --cache " + shell_quote(cache.string()) +
                                  " --threads \"${SLURM_CPUS_PER_TASK:-1}\"";
  const std::vector<ArrayScript> arrays = array_scripts(c, plan, o);
  const std::size_t first_run_array = plan.reference_jobs > 0 ? 1 : 0;
  result.run_arrays = arrays.size() - first_run_array;
  for (const ArrayScript& a : arrays) {
    const std::string comment = "array task i runs job " + std::to_string(a.first_job) + " + i (" +
                                std::to_string(a.tasks) + " tasks; see pathlab experiment CONFIG --list-jobs)";
    const std::string text =
        sbatch_script(c, o, logs, a.job_name, a.cpus, "0-" + std::to_string(a.tasks - 1), comment,
                      job_command + " --job \"$((" + std::to_string(a.first_job) + " + SLURM_ARRAY_TASK_ID))\"");
    const fs::path f = result.dir / (a.name + ".sbatch");
    write_text_atomically(f, text);
    result.files.push_back(f);
  }
  const fs::path merge = result.dir / "merge.sbatch";
  write_text_atomically(merge, sbatch_script(c, o, logs, "pathlab-" + c.name + "-merge", 1, "",
                                             "assembles the shards into runs.csv, summary.csv and costs.csv",
                                             "exec " + shell_quote(exe) + " merge " + shell_quote(out.string())));
  result.files.push_back(merge);

  result.submit = result.dir / "submit.sh";
  write_text_atomically(result.submit, submit_script(config, plan, result.dir, arrays, first_run_array));
  fs::permissions(result.submit, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
  return result;
}

int submit_slurm_scripts(const SlurmScripts& scripts) {
  bool found = false;
  if (const char* path = std::getenv("PATH")) {
    std::istringstream dirs(path);
    for (std::string d; std::getline(dirs, d, ':');)
      if (!d.empty() && ::access((fs::path(d) / "sbatch").c_str(), X_OK) == 0) found = true;
  }
  if (!found)
    throw std::runtime_error("sbatch is not on PATH: submit from a machine with the Slurm client (bash " +
                             scripts.submit.string() + ")");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::execl("/bin/bash", "bash", scripts.submit.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace pathlab::experiments
