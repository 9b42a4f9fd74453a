#include "arrays.hpp"

namespace twin::python {

py::array view(const double* data, size_t rows, size_t cols, size_t row_stride, py::handle owner) {
  static const double empty = 0;
  if (data == nullptr) data = &empty;  // NumPy needs an address even for no elements
  const auto item = static_cast<py::ssize_t>(sizeof(double));
  py::array out = cols == 0 ? py::array(py::dtype::of<double>(), {static_cast<py::ssize_t>(rows)}, {item}, data, owner)
                            : py::array(py::dtype::of<double>(),
                                        {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
                                        {static_cast<py::ssize_t>(row_stride) * item, item}, data, owner);
  // The buffer is the C++ side's record of what happened: a view must not change it.
  py::detail::array_proxy(out.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return out;
}

}  // namespace twin::python
