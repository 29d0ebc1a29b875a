// qdmp._core: the private pybind11 module behind the Python package.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_quat(py::module_& m);
void bind_dmp(py::module_& m);
void bind_sim(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "qdmp's C++ core. Use the qdmp package, not this module: it validates and documents the API.";
  bind_quat(m);
  bind_dmp(m);
  bind_sim(m);
}
