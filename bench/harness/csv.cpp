// CSV of every run (one row per result, run-list order) and the report files of a sweep.
#include <sstream>

#include "bench/harness/report.h"
#include "models/atomic_file.h"

namespace cmg::bench {
namespace {

std::string field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

template <class T>
std::string field(const std::optional<T>& v) {
  if (!v) return "";
  if constexpr (std::is_same_v<T, std::string>)
    return field(*v);
  else if constexpr (std::is_same_v<T, bool>)
    return *v ? "true" : "false";
  else
    return nlohmann::json(*v).dump();
}

}  // namespace

std::string csv_report(const SweepData& d) {
  std::ostringstream o;
  o << "run_id,index,instance,label,planner,seed,outcome,exit_code,signal,solved,status,"
       "status_code,time_s,wall_s,cpu_s,load_s,sdf_s,refine_s,search_s,postprocess_s,total_s,"
       "iterations,nodes,boxes,oracle_queries,path_length,path_length_translation,"
       "max_penetration,exact_max_penetration,revalidation_valid,replay_verdict,max_rss_mb,host,"
       "started_at,message\n";
  for (const auto& r : d.results) {
    o << field(r.run_id) << ',' << r.index << ',' << field(r.instance_name) << ',' << field(r.label)
      << ',' << field(r.planner) << ',' << r.seed << ',' << r.outcome << ',' << r.exit_code << ','
      << r.signal << ',' << (r.solved ? "true" : "false") << ',' << field(r.status) << ','
      << r.status_code << ',' << field(r.time_s) << ',' << nlohmann::json(r.wall_s).dump() << ','
      << field(r.cpu_s) << ',' << field(r.load_s) << ',' << field(r.sdf_s) << ','
      << field(r.refine_s) << ',' << field(r.search_s) << ',' << field(r.postprocess_s) << ','
      << field(r.total_s) << ',' << field(r.iterations) << ',' << field(r.nodes) << ','
      << field(r.boxes) << ',' << field(r.oracle_queries) << ',' << field(r.path_length) << ','
      << field(r.path_length_translation) << ',' << field(r.max_penetration) << ','
      << field(r.exact_max_penetration) << ',' << field(r.revalidation_valid) << ','
      << field(r.replay_verdict) << ',' << nlohmann::json(r.max_rss_mb).dump() << ','
      << field(r.host) << ',' << field(r.started_at) << ',' << field(r.message) << '\n';
  }
  return o.str();
}

std::vector<std::string> instance_names(const SweepData& d) {
  std::vector<std::string> names;
  for (const auto& f : d.spec.instances) names.push_back(instance_name(f));
  return names;
}

ReportFiles write_reports(const SweepData& d, const std::filesystem::path& out_dir) {
  ReportFiles files;
  files.markdown = out_dir / "report.md";
  files.csv = out_dir / "runs.csv";
  write_file_atomic(files.markdown, markdown_report(d));
  write_file_atomic(files.csv, csv_report(d));
  for (const auto& inst : instance_names(d)) {
    const auto f = out_dir / "ompl" / (inst + ".log");
    write_file_atomic(f, ompl_log(d, inst));
    files.ompl_logs.push_back(f);
  }
  return files;
}

}  // namespace cmg::bench
