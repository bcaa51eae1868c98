// The pieces of a VTK XML file with raw appended data (VTK's file-formats document: arrays
// appended after the XML, each preceded by its UInt64 byte count), shared by the DEM's .vtp
// (vtk_output.cc) and the supports' .vtp (vtk_supports.cc). Internal to dem/.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "cases/errors.h"
#include "cases/files.h"

namespace bbm::dem::vtk {

inline void check_finite(const double* v, size_t n, const std::string& what,
                         const std::string& path) {
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(v[k]))
      throw SolverError(path + ": refusing to write non-finite " + what + " values");
}

// The XML head (with each array's offset into the appended block) and the appended arrays,
// each made only when the file is written, one at a time, and freed after it: a writer that held
// every array and the appended bytes at once peaked at twice the file's size (a 24-gon per
// particle makes the file about 2 kB a particle), above the DEM's memory model
// (cases/scene.h, MemoryModel; Robust.MemoryModelBoundsTheMeasuredPeak).
class Appended {
 public:
  // `count` values, made by `make` when the file is written.
  template <class T>
  void array(std::ostringstream& xml, const char* type, const std::string& name, int components,
             size_t count, std::function<std::vector<T>()> make, const char* indent,
             bool field = false) {
    xml << indent << "<DataArray type=\"" << type << "\" Name=\"" << name
        << "\" NumberOfComponents=\"" << components << "\" ";
    // `field`: an array of FieldData, whose tuple count VTK's readers take from the head.
    if (field) xml << "NumberOfTuples=\"" << count / components << "\" ";
    xml << "format=\"appended\" offset=\"" << offset_ << "\"/>\n";
    offset_ += sizeof(uint64_t) + count * sizeof(T);
    writers_.push_back([make = std::move(make), count, name](std::ostream& out) {
      const std::vector<T> v = make();
      if (v.size() != count)
        throw SolverError("VTK: array " + name + " made " + std::to_string(v.size()) +
                          " values, not " + std::to_string(count));
      const uint64_t bytes = v.size() * sizeof(T);
      out.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
      out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(bytes));
    });
  }
  // An array at hand (small ones: the supports, field data).
  template <class T>
  void array(std::ostringstream& xml, const char* type, const std::string& name, int components,
             const std::vector<T>& v, const char* indent, bool field = false) {
    array<T>(xml, type, name, components, v.size(), [v] { return v; }, indent, field);
  }
  // A FieldData string, inline: VTK's XML format writes a String array in ASCII as the
  // character codes of each string followed by a 0 (vtkXMLWriter's own encoding).
  static void text(std::ostringstream& xml, const std::string& name, const std::string& value,
                   const char* indent) {
    xml << indent << "<DataArray type=\"String\" Name=\"" << name
        << "\" NumberOfTuples=\"1\" format=\"ascii\">\n" << indent << " ";
    for (unsigned char c : value) xml << static_cast<int>(c) << ' ';
    xml << "0\n" << indent << "</DataArray>\n";
  }
  void write_data(std::ostream& out) const {
    for (const auto& w : writers_) w(out);
  }

 private:
  uint64_t offset_ = 0;
  std::vector<std::function<void(std::ostream&)>> writers_;
};

// The head's first lines, up to the Piece's own attributes.
inline void head(std::ostringstream& x) {
  x << "<?xml version=\"1.0\"?>\n"
       "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\">\n  <PolyData>\n";
}

// The file: the head, the appended bytes, the tail; under a temporary name, then renamed.
inline void write(const std::string& path, const std::ostringstream& x, const Appended& a) {
  write_atomically(path, [&](std::ostream& out) {
    out << x.str();
    a.write_data(out);
    out << "\n  </AppendedData>\n</VTKFile>\n";
  });
}

}  // namespace bbm::dem::vtk
