// The pieces of a VTK XML file with raw appended data (VTK's file-formats document: arrays
// appended after the XML, each preceded by its UInt64 byte count), shared by the DEM's .vtp
// (vtk_output.cc) and the supports' .vtp (vtk_supports.cc). Internal to dem/.
#pragma once

#include <cmath>
#include <cstdint>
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

// The XML head (with each array's offset into the appended block) and the appended bytes.
class Appended {
 public:
  // `field`: an array of FieldData, whose tuple count VTK's readers take from the head.
  template <class T>
  void array(std::ostringstream& xml, const char* type, const std::string& name, int components,
             const std::vector<T>& v, const char* indent, bool field = false) {
    xml << indent << "<DataArray type=\"" << type << "\" Name=\"" << name
        << "\" NumberOfComponents=\"" << components << "\" ";
    if (field) xml << "NumberOfTuples=\"" << v.size() / components << "\" ";
    xml << "format=\"appended\" offset=\"" << data_.size() << "\"/>\n";
    const uint64_t bytes = v.size() * sizeof(T);
    put(&bytes, sizeof bytes);
    put(v.data(), bytes);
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
  const std::string& data() const { return data_; }

 private:
  void put(const void* p, size_t n) { data_.append(static_cast<const char*>(p), n); }
  std::string data_;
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
    out.write(a.data().data(), static_cast<std::streamsize>(a.data().size()));
    out << "\n  </AppendedData>\n</VTKFile>\n";
  });
}

}  // namespace bbm::dem::vtk
