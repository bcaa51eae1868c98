// What the subcommands share (compare/cli/): the one-line summaries and warnings on the
// terminal, a case printed for a person, the failure lines, and number formats. Internal to
// compare/cli/.
#pragma once

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/compare.h"
#include "compare/report/output_folder.h"

namespace bbm::compare::cli {

// A case's JSON as it will read once its files are in place: paths into the staging folder
// become paths into the output folder.
nlohmann::json in_place(nlohmann::json j, const OutputFolder& folder);
// SolverError naming the first metric that is not finite (nothing is written then).
void check_finite(const Scene& s, const std::map<std::string, double>& m);
std::string fixed(double v, int prec);
std::string sci(double v, int prec);
// "case: gate metric (on) = v outside [min, max]"
std::string gate_failure(const CaseComparison& c, const GateResult& g);
// Why the FEM study stopped short of fem.tolerance, for the one-line summaries ("" if it did not).
std::string tolerance_note(const fem::Study& st);
// A required FEM value not certified, or a gate that cannot be judged, fails the run (exit 1).
void add_unconverged(const CaseComparison& c, std::vector<std::string>& failures);
// One warning per deprecated key the scene still uses (stderr).
void warn_deprecated(const Scene& s);
// A failed DEM run is written into the reports first, then fails the command (exit 3): one
// line, the first failure, and how many more there were.
void throw_solver_failures(const std::vector<std::string>& f);
// Where the DEM is out of its depth: one line each on stderr (the report carries them too).
void warn(const CaseComparison& c);
// The failure of a case, for report.md.
std::string failure_md(const CaseComparison& c);
// A case for a person at a terminal: both solvers' sizes and times, Table 3, the gates.
void print_case(const CaseComparison& c, std::ostream& out);

}  // namespace bbm::compare::cli
