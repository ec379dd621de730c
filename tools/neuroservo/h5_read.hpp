#pragma once
/// @file h5_read.hpp
/// Reading `neuroservo dataset` files (HDF5) for the sub-commands that consume them (train,
/// eval): whole datasets as doubles, attributes, and errors that name the file and the entry.
#include <H5Cpp.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace neuroservo::cli::h5 {

struct Array {
  std::vector<hsize_t> dims;
  std::vector<double> v;
  std::size_t rows() const { return dims.empty() ? 0 : dims[0]; }
  /// Values per row (product of the dimensions after the first).
  std::size_t row_size() const {
    std::size_t n = 1;
    for (std::size_t a = 1; a < dims.size(); ++a) n *= dims[a];
    return n;
  }
  double at(std::size_t row, std::size_t j = 0) const { return v[row * row_size() + j]; }
};

class In {
 public:
  explicit In(std::string path) : path_(std::move(path)) {
    H5::Exception::dontPrint();
    try {
      file_.openFile(path_, H5F_ACC_RDONLY);  // not a copy-assignment: deprecated in HDF5 1.10
    } catch (const H5::Exception&) {
      throw std::runtime_error("'" + path_ + "': cannot open as an HDF5 file");
    }
  }
  const std::string& path() const { return path_; }
  bool has(const std::string& name) const { return file_.nameExists(name); }
  /// The dataset `name`; `row_size` (when > 0) is the number of values per row it must have.
  Array read(const std::string& name, std::size_t row_size = 0) const {
    if (!has(name)) throw std::runtime_error("'" + path_ + "': has no dataset '" + name + "'");
    H5::DataSet ds = file_.openDataSet(name);
    H5::DataSpace sp = ds.getSpace();
    Array a;
    a.dims.resize(std::size_t(sp.getSimpleExtentNdims()));
    sp.getSimpleExtentDims(a.dims.data());
    hsize_t n = 1;
    for (hsize_t d : a.dims) n *= d;
    a.v.resize(n);
    ds.read(a.v.data(), H5::PredType::NATIVE_DOUBLE);
    if (row_size > 0 && a.row_size() != row_size)
      throw std::runtime_error("'" + path_ + "': dataset '" + name + "' has " +
                               std::to_string(a.row_size()) + " values per sample, expected " +
                               std::to_string(row_size));
    return a;
  }
  std::string attr_string(const std::string& name) const {
    if (!file_.attrExists(name))
      throw std::runtime_error("'" + path_ + "': has no attribute '" + name +
                               "' (not a neuroservo dataset file?)");
    H5::Attribute a = file_.openAttribute(name);
    std::string s;
    a.read(a.getStrType(), s);
    return s;
  }
  double attr_double(const std::string& name) const {
    if (!file_.attrExists(name))
      throw std::runtime_error("'" + path_ + "': has no attribute '" + name + "'");
    H5::Attribute a = file_.openAttribute(name);
    double v = 0;
    a.read(H5::PredType::NATIVE_DOUBLE, &v);
    return v;
  }
  /// A numeric attribute of `count` values (e.g. J_u, 4 x 3 row-major): an error names the
  /// attribute and both counts.
  std::vector<double> attr_doubles(const std::string& name, std::size_t count) const {
    if (!file_.attrExists(name))
      throw std::runtime_error("'" + path_ + "': has no attribute '" + name + "'");
    H5::Attribute a = file_.openAttribute(name);
    const hssize_t n = a.getSpace().getSimpleExtentNpoints();
    if (n != hssize_t(count))
      throw std::runtime_error("'" + path_ + "': attribute '" + name + "' has " +
                               std::to_string(n) + " values, expected " + std::to_string(count));
    std::vector<double> v(count);
    a.read(H5::PredType::NATIVE_DOUBLE, v.data());
    return v;
  }

 private:
  std::string path_;
  H5::H5File file_;
};

}  // namespace neuroservo::cli::h5
