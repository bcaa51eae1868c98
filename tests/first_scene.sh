#!/usr/bin/env bash
# The README's "Your first scene", exactly: its toml block saved as the file it names, its sh
# block run line by line from a folder where `build` is this build folder and `compare` the
# source tree's (as from the repository's root after `make build`), then what the section
# promises checked. The picture line needs VTK's Python: Debian's /usr/bin/python3 with
# python3-vtk9 (.ci/debian-packages.txt), else ParaView's pvbatch in its place (the two cannot
# be installed together on bookworm); with neither the rest runs and the test is skipped (77).
# Usage: first_scene.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
src=$1 build=$2 work=$3
readme="$src/README.md"
section=$(awk '/^## Your first scene/{on=1; next} /^## /{on=0} on' "$readme")
[ -n "$section" ] || { echo "first_scene: no 'Your first scene' section in $readme"; exit 1; }
block() { awk -v lang="$1" '$0 == "```" lang {on=1; next} /^```/{on=0} on' <<< "$section"; }
rm -rf "$work" && mkdir -p "$work" && cd "$work"
ln -s "$build" build
ln -s "$src/compare" compare
vtk_python=/usr/bin/python3
if ! /usr/bin/python3 -c "import vtkmodules.vtkIOXML, numpy" 2>/dev/null; then
  vtk_python=$(command -v pvbatch || true)
fi
name=$(block toml | sed -n 's/^name = "\(.*\)".*/\1/p')
[ "$name" = "my_beam" ] || { echo "first_scene: the scene is not my_beam"; exit 1; }
block toml > my_beam.toml
rm -rf "$build/run/my_beam"
n=0
picture=0 skipped=""
while IFS= read -r cmd; do
  [ -n "$cmd" ] || continue
  if [[ "$cmd" == *paraview_case.py* ]]; then
    picture=1
    if [ -z "$vtk_python" ]; then
      skipped="neither python3-vtk9 nor ParaView's pvbatch is installed: '$cmd' not run"
      continue
    fi
    cmd=${cmd/\/usr\/bin\/python3/$vtk_python}
  fi
  echo "+ $cmd"
  bash -c "$cmd" > "out.$n" 2>&1 || { cat "out.$n"; echo "first_scene: '$cmd' failed"; exit 1; }
  n=$((n + 1))
done <<< "$(block sh)"
[ "$n" -ge 2 ] || { echo "first_scene: expected the run and the report commands"; exit 1; }
out="$build/run/my_beam"
for f in report.md results.json results.csv dem_my_beam.vtp supports_my_beam.vtp fem_my_beam.vtu \
         my_beam.vtm; do
  [ -f "$out/$f" ] || { echo "first_scene: $out/$f missing"; exit 1; }
done
[ "$picture" -eq 1 ] || { echo "first_scene: the sh block draws no picture"; exit 1; }
# The report as the section describes it: beam theory beside both solvers, resultants.
report=$(cat "out.1")
for needle in "u_y at midspan" "|M| at midspan" "closed form" "Load introduction"; do
  grep -qF "$needle" <<< "$report" || { echo "first_scene: report lacks '$needle'"; exit 1; }
done
if [ -n "$skipped" ]; then echo "first_scene: skipped: $skipped"; exit 77; fi
[ -s my_beam.png ] || { echo "first_scene: the picture my_beam.png was not drawn"; exit 1; }
echo "first_scene: the README's commands ran and wrote what it says, and the picture"
