// Bindings of the toolpath subsystem (arc fitting): numpy arrays in and out,
// converting and calling only. InputError becomes ValueError through the
// translator registered in bindings.cpp.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "toolpath/arcfit.hpp"

namespace py = pybind11;
using namespace intaglio;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The (N, 3) float64 points of `obj`, or InputError naming the shape as
// numpy writes it ("fit_polyline needs (N, 3) points, got shape (3, 2)").
DoubleArray polyline_points(const py::object& obj, const char* fn) {
    DoubleArray a = DoubleArray::ensure(obj);
    if (!a) throw InputError(std::string(fn) + " needs (N, 3) points of numbers");
    if (a.ndim() != 2 || a.shape(1) != 3) {
        std::string got = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
        got += a.ndim() == 1 ? ",)" : ")";
        throw InputError(std::string(fn) + " needs (N, 3) points, got shape " + got);
    }
    return a;
}

py::array_t<double> to_points(const std::vector<Vec3>& p) {
    py::array_t<double> out({py::ssize_t(p.size()), py::ssize_t(3)});
    double* o = out.mutable_data();
    for (std::size_t k = 0; k < p.size(); ++k) {
        o[3 * k] = p[k].x;
        o[3 * k + 1] = p[k].y;
        o[3 * k + 2] = p[k].z;
    }
    return out;
}

py::array_t<bool> to_bools(const std::vector<std::uint8_t>& v) {
    py::array_t<bool> out(py::ssize_t(v.size()));
    bool* o = out.mutable_data();
    for (std::size_t k = 0; k < v.size(); ++k) o[k] = v[k] != 0;
    return out;
}

py::tuple fitted_to_python(const toolpath::FittedPath& f) {
    const py::ssize_t m = py::ssize_t(f.ends.size());
    py::array_t<std::int64_t> ends(m);
    py::array_t<double> centers({m, py::ssize_t(2)});
    py::array_t<double> sweeps(m);
    std::copy(f.ends.begin(), f.ends.end(), ends.mutable_data());
    std::copy(f.sweeps.begin(), f.sweeps.end(), sweeps.mutable_data());
    double* c = centers.mutable_data();
    for (std::size_t k = 0; k < f.centers.size(); ++k) {
        c[2 * k] = f.centers[k].x;
        c[2 * k + 1] = f.centers[k].y;
    }
    return py::make_tuple(to_points(f.points), ends, to_bools(f.is_arc), centers, to_bools(f.ccw), sweeps);
}

}  // namespace

void bind_toolpath(py::module_& m) {
    // ==== toolpath: arc fitting ====
    m.def(
        "fit_polyline",
        [](const py::object& points, double tolerance, bool arcs, bool helical, bool merge_lines, double min_radius,
           double max_radius, double max_sweep) {
            DoubleArray pts = polyline_points(points, "fit_polyline");
            toolpath::ArcFitSettings s{tolerance, arcs, helical, merge_lines, min_radius, max_radius, max_sweep};
            const double* xyz = pts.data();
            const std::size_t n = std::size_t(pts.shape(0));
            toolpath::FittedPath f;
            {
                py::gil_scoped_release release;
                f = toolpath::fit_polyline(xyz, n, s);
            }
            return fitted_to_python(f);
        },
        py::arg("points"), py::arg("tolerance"), py::arg("arcs") = true, py::arg("helical") = true,
        py::arg("merge_lines") = true, py::arg("min_radius") = 0.05, py::arg("max_radius") = 5000.0,
        py::arg("max_sweep") = toolpath::kDefaultMaxSweep,
        "Replace the (N, 3) polyline `points` (mm) by lines and XY arcs within `tolerance` mm both ways\n"
        "(contract in native/src/toolpath/arcfit.hpp). Returns (points, ends, is_arc, centers, ccw,\n"
        "sweeps): the deduplicated (M, 3) vertices; per element its end vertex (int64), whether it is an\n"
        "arc, its XY centre (NaN for lines), G3 (True) or G2, and its swept angle in radians (0 for lines).");
    m.def(
        "dedupe_polyline",
        [](const py::object& points, double eps) {
            DoubleArray pts = polyline_points(points, "dedupe_polyline");
            const double* xyz = pts.data();
            const std::size_t n = std::size_t(pts.shape(0));
            std::vector<Vec3> out;
            {
                py::gil_scoped_release release;
                out = toolpath::dedupe_polyline(xyz, n, eps);
            }
            return to_points(out);
        },
        py::arg("points"), py::arg("eps") = toolpath::kDedupeDistance,
        "The (N, 3) polyline without vertices within eps mm of the previous kept one; the last vertex is\n"
        "kept (replacing a duplicate before it), so closed loops stay closed.");
}
