// The phases of parse_scene (cases/scene.cc): a scene's tables read one after another
// (cases/scene_read.cc), each read phase checking what its table alone can say, and the checks
// across tables after the tables they need (cases/scene_validate.cc). parse_scene calls them in
// one fixed order, and the first error in that order is the one reported.
// Internal to the scene's loading, like cases/scene_reader.h.
#pragma once

#include "cases/scene.h"
#include "cases/scene_reader.h"

namespace bbm::scene_detail {

// What every phase reads from: the parsed document (the --set overrides applied), where its
// errors point, and the reader of its top level. The phases share that one reader: it records
// the tables and keys they use, so that what none of them used is an unknown key at the end.
struct SceneInput {
  const toml::table& doc;
  const Context& ctx;
  TableReader& root;
};

// Reading (cases/scene_read.cc), in parse_scene's order.
void read_identity(const SceneInput& in, Scene& s);  // name, description, family, max_memory_mib
void read_geometry(const SceneInput& in, Scene& s);  // [geometry]
void read_material(const SceneInput& in, Scene& s);  // [material]
void read_supports(const SceneInput& in, Scene& s);  // [supports], with [[supports.bearing]]
void read_loads(const SceneInput& in, Scene& s);     // [loads.<edge>] and [[loads.patch]]
void read_dem(const SceneInput& in, Scene& s);       // [dem]
void read_fem(const SceneInput& in, Scene& s);       // [fem], when given
void read_analytic(const SceneInput& in, Scene& s);  // analytic
void read_paper(const SceneInput& in, Scene& s);     // [paper], when given
void read_gates(const SceneInput& in, Scene& s);     // [[gates]]
void read_compare(const SceneInput& in, Scene& s);   // [compare], when given

// Checks across tables and the warnings on keys nothing uses (cases/scene_validate.cc), each
// after the tables it reads. Each throws InputError naming the key it points at.
void check_supports_hold(const SceneInput& in, const Scene& s);      // no rigid-body mode free
void check_some_load(const SceneInput& in, const Scene& s);          // a non-zero load somewhere
void warn_unused_dem_keys(const SceneInput& in, Scene& s);           // Scene::warnings
void check_dem_solver_takes_bearings(const SceneInput& in, const Scene& s);
void check_particle_budget(const SceneInput& in, const Scene& s);    // dem.max_particles
void check_stiffness_plane(const SceneInput& in, const Scene& s);    // stiffness vs plane strain
void check_fem_first_level(const SceneInput& in, const Scene& s);    // fem.max_dofs
void check_analytic(const SceneInput& in, const Scene& s);           // the closed form applies
// The DEM and the FEM's first level must fit max_memory_mib; sets fem.memory_max_dofs.
void check_memory_budget(const SceneInput& in, Scene& s);

}  // namespace bbm::scene_detail
