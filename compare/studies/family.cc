#include "compare/studies/family.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "compare/fields.h"

namespace bbm::compare {

namespace {

// The same test as the FEM study's (analyse_convergence): changes that do not shrink (observed
// order <= 0.3) on the last two members, here with the magnitude growing at every step as the
// spacing falls. A converging trend (the DEM deflection 0.398, 0.437, 0.458 mm: order 0.86) is
// not flagged.
void judge(FamilyTrend& t) {
  const size_t n = t.value.size();
  if (n < 3) return;
  bool growing = true;
  for (size_t k = 1; k < n; ++k) growing &= std::abs(t.value[k]) > std::abs(t.value[k - 1]);
  const double d1 = t.value[n - 2] - t.value[n - 3], d2 = t.value[n - 1] - t.value[n - 2];
  const double ratio = t.spacing[n - 2] / t.spacing[n - 1];
  t.order = std::log(std::abs(d1) / std::abs(d2)) / std::log(ratio);
  t.exponent = std::log(std::abs(t.value[n - 1]) / std::abs(t.value[n - 2])) /
               std::log(t.spacing[n - 1] / t.spacing[n - 2]);
  t.singular = growing && !(t.order > 0.3);
}

std::string list(const std::vector<double>& v, int prec) {
  std::ostringstream o;
  o << std::setprecision(prec);
  for (size_t k = 0; k < v.size(); ++k) o << (k ? ", " : "") << v[k];
  return o.str();
}

}  // namespace

std::vector<FamilyTrend> particle_size_families(std::vector<CaseComparison>& cases) {
  std::map<std::string, std::vector<CaseComparison*>> families;
  for (CaseComparison& c : cases)
    if (!c.scene.family.empty() && !c.dem.failed()) families[c.scene.family].push_back(&c);
  std::vector<FamilyTrend> out;
  for (auto& [name, members] : families) {
    if (members.size() < 3) continue;
    std::sort(members.begin(), members.end(), [](const CaseComparison* a, const CaseComparison* b) {
      return a->scene.dem.spacing > b->scene.dem.spacing;
    });
    std::vector<std::string> names = paired_metric_names();
    for (const ExtremeSpec& e : extreme_specs()) names.push_back(eq10_name(e.metric));
    for (const std::string& k : names) {
      for (const char* side : {"dem", "fem", "ratio"}) {
        FamilyTrend t{name, k, side, {}, {}};
        for (const CaseComparison* c : members) {
          const std::string sd = side;
          double v = NAN;
          if (sd == "dem" && c->dem_metrics.count(k)) v = c->dem_metrics.at(k);
          if (sd == "fem" && c->fem.metrics.count(k)) v = c->fem.metrics.at(k).value;
          if (sd == "ratio" && c->ratios.count(k)) v = c->ratios.at(k);
          if (!std::isfinite(v)) break;
          t.spacing.push_back(c->scene.dem.spacing);
          t.value.push_back(v);
        }
        if (t.value.size() != members.size()) continue;
        judge(t);
        out.push_back(t);
      }
    }
    // Flag: a metric singular on either side is singular as a comparison.
    for (const FamilyTrend& t : out) {
      if (t.family != name || !t.singular) continue;
      std::ostringstream why;
      why << "singular in particle size: family " << name << ", " << t.side << " values "
          << list(t.value, 4) << " at spacings " << list(t.spacing, 3)
          << " (grows as the discs shrink, order " << std::setprecision(2) << t.order << ")";
      for (CaseComparison* c : members) {
        auto mark = [&](std::map<std::string, Verdict>& vs) {
          auto it = vs.find(t.metric);
          if (it == vs.end()) return;
          const Location at = it->second.location;
          it->second = Verdict::with_reason(Status::singular, why.str());
          it->second.observed_exponent = t.exponent;
          it->second.location = at;
        };
        if (t.side == "dem") mark(c->dem_verdicts);
        if (t.side == "fem") mark(c->fem_verdicts);
        mark(c->ratio_verdicts);
        for (GateResult& g : c->gates)
          if (g.gate.metric == t.metric && !g.skipped &&
              (g.gate.on == "ratio" || (g.gate.on == "analytic_ratio") == (t.side == "dem"))) {
            g.skipped = true;
            g.pass = false;
            g.note = "singular in particle size (family " + name + "): never gated";
          }
      }
    }
  }
  return out;
}

std::string families_md(const std::vector<FamilyTrend>& trends) {
  if (trends.empty()) return "";
  std::ostringstream o;
  o << "A metric whose magnitude grows at every step as the discs shrink, with changes that do "
       "not shrink (observed order <= 0.3), is singular in particle size: flagged, never gated. "
       "The exponent is that of v ~ spacing^a over the last two members.\n\n"
       "| family | metric | side | spacings [m] | values | order | exponent a | verdict |\n"
       "|---|---|---|---|---|---|---|---|\n";
  for (const bool flagged : {true, false})
    for (const FamilyTrend& t : trends) {
      if (t.singular != flagged) continue;
      o << "| " << t.family << " | " << t.metric << " | " << t.side << " | "
        << list(t.spacing, 3) << " | " << list(t.value, 4) << " | " << std::setprecision(2)
        << t.order << " | " << t.exponent << " | "
        << (t.singular ? "**singular in particle size**" : "converging or undetermined")
        << " |\n";
    }
  return o.str();
}

}  // namespace bbm::compare
