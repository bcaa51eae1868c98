// The outputs of one comparison (compare/compare.h): its results.json object, CSV rows, and the
// Markdown and terminal tables of the report (compare/report/tables.cc, case_json.cc).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/compare.h"

namespace bbm::compare {

// The DESIGN.md results.json object of one case.
nlohmann::json case_json(const CaseComparison& c);

// CSV rows: case,lambda,metric,dem,fem,fem_error,singular,ratio,analytic
std::string csv_header();
std::string csv_rows(const CaseComparison& c);

// Table 3 of the paper in its layout, the paper's numbers beside ours (Markdown / terminal).
std::string table3_md(const CaseComparison& c);
std::string table3_text(const CaseComparison& c);
// Derived gates and regression bands in two tables.
std::string gates_md(const std::vector<const CaseComparison*>& cases);
// Each method's stress extremes with their places and each method at the other's place.
std::string extremes_md(const CaseComparison& c);
// The DEM body's extents beside the scene's, and the warnings of the case.
std::string body_md(const CaseComparison& c);
// A short reading of one case in words, from its numbers.
std::string reading_md(const CaseComparison& c);

}  // namespace bbm::compare
