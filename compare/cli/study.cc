// bbm study: the accuracy-against-cost sweep of a scene or family (compare/studies/study.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cases/errors.h"
#include "compare/cli/commands.h"
#include "compare/report/paths.h"
#include "compare/report/report.h"
#include "compare/studies/study.h"

namespace bbm::compare {

namespace fs = std::filesystem;

int cmd_study(const StudyOptions& opt, std::ostream& out) {
  StudyOptions o = opt;
  if (o.out_dir.empty()) {
    const std::string b = build_dir_of_executable();
    if (b.empty())
      throw InputError("--out", "", "no default output folder: this bbm does not sit in a build "
                                    "folder (pass --out DIR)");
    o.out_dir = (fs::path(b) / "study" / fs::path(o.target).stem()).string();
  }
  ensure_dir(o.out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<SceneStudy> studies = run_study(o, o.quiet ? nullptr : &out);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<std::string> failed;
  for (const SceneStudy& st : studies)
    for (const StudyPoint& p : st.points)
      if (p.status == "failed") failed.push_back(st.scene.name + ": " + point_label(p) + ": " + p.note);
  write_file_atomic((fs::path(o.out_dir) / "study.csv").string(), study_csv(studies));
  write_file_atomic((fs::path(o.out_dir) / "report.md").string(), study_md(studies, o));
  write_file_atomic((fs::path(o.out_dir) / "study.json").string(),
                    study_json(studies, o).dump(2) + "\n");
  if (!o.quiet)
    for (const SceneStudy& st : studies) out << "\n" << st.scene.name << "\n" << cheapest_md(st);
  out << "study: " << studies.size() << " scene(s), ";
  size_t n = 0;
  for (const SceneStudy& st : studies) n += st.points.size();
  out << n << " points in " << std::fixed << std::setprecision(1) << wall << " s; "
      << (fs::path(o.out_dir) / "study.json").string() << "\n";
  if (!failed.empty())
    throw SolverError(failed.front() + (failed.size() > 1 ? " (and " +
                                                                std::to_string(failed.size() - 1) +
                                                                " more, see study.json)"
                                                          : ""));
  return 0;
}

}  // namespace bbm::compare
