// NumPy views of C++ buffers. A view does not copy: it points into memory that
// a Python object owns (its base), so the buffer lives as long as any view of it.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cstddef>
#include <vector>

namespace twin::python {

namespace py = pybind11;

// `rows` x `cols` doubles starting at `data`, a row every `row_stride` doubles,
// read-only, kept alive by `owner`. cols == 0: a vector of `rows`.
py::array view(const double* data, size_t rows, size_t cols, size_t row_stride, py::handle owner);

inline py::array view(const std::vector<double>& values, py::handle owner) {
  return view(values.data(), values.size(), 0, 1, owner);
}

template <size_t N>
py::array view(const std::vector<std::array<double, N>>& rows, py::handle owner) {
  return view(rows.empty() ? nullptr : rows.front().data(), rows.size(), N, N, owner);
}

}  // namespace twin::python
