// Bindings of the stock simulation (the narrow-band Stock, its meshes and deviation) and the height map of the rest stock: numpy arrays in and out, converting and calling only
// (bind_support.hpp for the shared pieces).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "bind_support.hpp"
#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"
#include "simulation/heightmap.hpp"
#include "simulation/stock.hpp"

using namespace intaglio;
using namespace intaglio::bindings;

void bind_simulation(py::module_& m) {
    // ==== simulation ====
    {
        auto to_arrays = [](const SimMesh& mesh) {
            py::ssize_t nv = py::ssize_t(mesh.vertices.size() / 3), nt = py::ssize_t(mesh.triangles.size() / 3);
            py::array_t<double> v({nv, py::ssize_t(3)});
            py::array_t<std::int32_t> t({nt, py::ssize_t(3)});
            std::copy(mesh.vertices.begin(), mesh.vertices.end(), v.mutable_data());
            std::copy(mesh.triangles.begin(), mesh.triangles.end(), t.mutable_data());
            return py::make_tuple(v, t);
        };
        auto token_of = [](const py::object& cancel) {
            std::shared_ptr<CancelToken> token;
            if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
            return token;
        };
        auto vec3_of = [](const py::object& o, const char* what) {
            DoubleArray a = DoubleArray::ensure(o);
            if (!a || a.size() != 3) throw InputError(std::string(what) + " must be 3 numbers (x, y, z)");
            const double* d = a.data();
            return Vec3{d[0], d[1], d[2]};
        };
        py::class_<Stock, std::shared_ptr<Stock>>(
            m, "Stock",
            "Stock-removal simulator: a narrow-band signed distance field of the remaining material in\n"
            "sparse 8^3 bricks (values only near the surface), cut by the exact swept volumes of linear\n"
            "cutter moves, contoured by manifold dual contouring. Not safe to use from two threads at once.")
        .def(py::init([vec3_of](const py::object& lo, const py::object& hi, double resolution) {
                 return std::make_shared<Stock>(vec3_of(lo, "min_corner"), vec3_of(hi, "max_corner"), resolution);
             }),
             py::arg("min_corner"), py::arg("max_corner"), py::arg("resolution"),
             "A box of material from min_corner to max_corner (mm); resolution is the cell size in mm.")
        .def(
            "cut",
            [token_of](Stock& s, const CutterShape& cutter, const py::array& path_in, int threads,
                       const py::object& progress_cb, const py::object& cancel) {
                DoubleArray path = DoubleArray::ensure(path_in);
                if (!path) throw InputError("cut: path must be an array of numbers");
                require_shape(path, "path", 3);
                const double* p = path.data();
                std::size_t n = std::size_t(path.shape(0));
                Progress progress;
                run_with_progress(progress, progress_cb, token_of(cancel), [&]() {
                    s.cut(cutter, p, n, threads, &progress);
                    return 0;
                });
            },
            py::arg("cutter"), py::arg("path"), py::arg("threads") = 0, py::arg("progress") = py::none(),
            py::arg("cancel") = py::none(),
            "Remove what the cutter sweeps while its tip moves linearly through path (K, 3) points (mm);\n"
            "one point cuts the cutter at rest. The shaft reaches up without end. A cancelled cut leaves\n"
            "the stock partly cut. Same bits at any thread count.")
        .def(
            "mesh",
            [to_arrays, token_of](const Stock& s, double simplify, int threads, const py::object& progress_cb,
                                  const py::object& cancel) {
                Progress progress;
                SimMesh mesh = run_with_progress(progress, progress_cb, token_of(cancel),
                                                 [&]() { return s.mesh_dual(simplify, threads, &progress); });
                return to_arrays(mesh);
            },
            py::arg("simplify") = 0.0, py::arg("threads") = 0, py::arg("progress") = py::none(),
            py::arg("cancel") = py::none(),
            "Dual-contour the remaining material: returns (vertices (N,3) float64, triangles (M,3) int32),\n"
            "a closed, oriented (counter-clockwise seen from outside) manifold. simplify > 0 merges octree\n"
            "cells (up to 8^3) while the merged quadratic error function's residual stays below simplify\n"
            "(mm^2) and the merge keeps the topology.")
        .def(
            "mesh_marching_cubes",
            [to_arrays, token_of](const Stock& s, int threads, const py::object& progress_cb,
                                  const py::object& cancel) {
                Progress progress;
                SimMesh mesh = run_with_progress(progress, progress_cb, token_of(cancel),
                                                 [&]() { return s.mesh_marching_cubes(threads, &progress); });
                return to_arrays(mesh);
            },
            py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
            "Marching cubes on the same field and the same exact edge crossings (for comparison).")
        .def(
            "removed_volume",
            [token_of](const Stock& s, int threads, const py::object& progress_cb, const py::object& cancel) {
                Progress progress;
                return run_with_progress(progress, progress_cb, token_of(cancel),
                                         [&]() { return s.removed_volume(threads, &progress); });
            },
            py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
            "The volume removed from the stock box (mm^3), integrated over its columns from the exact swept\n"
            "volumes (4 x 4 samples per cell), not from a mesh: the dual-contoured mesh cannot follow grooves\n"
            "narrower than a cell. Within 1 % of manifold3d at 0.1 mm on shallow V grooves (see Stock in\n"
            "native/src/simulation/stock.hpp for the limits).")
        .def_property_readonly("resolution", &Stock::resolution)
        .def_property_readonly("min_corner", [](const Stock& s) { return py::make_tuple(s.lo().x, s.lo().y, s.lo().z); })
        .def_property_readonly("max_corner", [](const Stock& s) { return py::make_tuple(s.hi().x, s.hi().y, s.hi().z); })
        .def_property_readonly("move_count", &Stock::move_count, "Linear moves cut so far.")
        .def_property_readonly("stored_brick_count", &Stock::stored_brick_count,
                               "Bricks of 8^3 corners that hold values (near the surface).")
        .def_property_readonly("memory_bytes", &Stock::memory_bytes, "Approximate memory of the field and moves.")
        .def("__repr__", [](const Stock& s) {
            return "<intaglio_native.Stock h=" + std::to_string(s.resolution()) + " mm, " +
                   std::to_string(s.move_count()) + " moves, " + std::to_string(s.stored_brick_count()) +
                   " stored bricks>";
        });
        m.def(
            "sweep_distance",
            [](const CutterShape& cutter, const py::object& a, const py::object& b, const py::array& points_in) {
                auto v3 = [](const py::object& o, const char* what) {
                    DoubleArray arr = DoubleArray::ensure(o);
                    if (!arr || arr.size() != 3) throw InputError(std::string(what) + " must be 3 numbers (x, y, z)");
                    return Vec3{arr.data()[0], arr.data()[1], arr.data()[2]};
                };
                Vec3 pa = v3(a, "start"), pb = v3(b, "end");
                DoubleArray pts = DoubleArray::ensure(points_in);
                if (!pts) throw InputError("sweep_distance: points must be an array of numbers");
                require_shape(pts, "points", 3);
                SweepCutter sc(cutter);
                py::ssize_t n = pts.shape(0);
                py::array_t<double> d(n);
                py::array_t<double> g({n, py::ssize_t(3)});
                const double* p = pts.data();
                double* dd = d.mutable_data();
                double* gg = g.mutable_data();
                for (py::ssize_t i = 0; i < n; ++i) {
                    Vec3 grad;
                    dd[i] = sc.sweep_distance(pa, pb, {p[3 * i], p[3 * i + 1], p[3 * i + 2]}, INFINITY, &grad);
                    gg[3 * i] = grad.x; gg[3 * i + 1] = grad.y; gg[3 * i + 2] = grad.z;
                }
                return py::make_tuple(d, g);
            },
            py::arg("cutter"), py::arg("start"), py::arg("end"), py::arg("points"),
            "Signed distance (N,) and its gradient (N,3) from points (N,3) to the solid the cutter sweeps\n"
            "while its tip moves from start to end (the shaft reaching up without end): exact outside,\n"
            "the deepest single position's depth inside (exact for ball cutters). The simulator's primitive.");
        m.def(
            "deviation",
            [token_of](const py::array& points_in, const Surface& surface, int threads, const py::object& progress_cb,
                       const py::object& cancel) {
                DoubleArray pts = DoubleArray::ensure(points_in);
                if (!pts) throw InputError("deviation: points must be an array of numbers");
                require_shape(pts, "points", 3);
                const double* p = pts.data();
                std::size_t n = std::size_t(pts.shape(0));
                Progress progress;
                std::vector<double> d = run_with_progress(progress, progress_cb, token_of(cancel), [&]() {
                    return signed_deviation(surface, p, n, threads, &progress);
                });
                py::array_t<double> out(py::ssize_t(d.size()));
                std::copy(d.begin(), d.end(), out.mutable_data());
                return out;
            },
            py::arg("points"), py::arg("surface"), py::arg("threads") = 0, py::arg("progress") = py::none(),
            py::arg("cancel") = py::none(),
            "Signed distance (N,) from each point (N,3) to the nearest triangle of surface: positive where\n"
            "the point is outside/above the model (material left over), negative inside/below it (a gouge).\n"
            "Inside means an odd number of model crossings on the vertical ray up from the point, which also\n"
            "suits open height-field models.");
    }

    // ==== height map (the stock as earlier operations leave it) ====
    {
        auto token_of = [](const py::object& cancel) {
            std::shared_ptr<CancelToken> token;
            if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
            return token;
        };
        auto corner = [](const py::object& o, const char* what) {
            DoubleArray a = DoubleArray::ensure(o);
            if (!a || a.size() != 3) throw InputError(std::string(what) + " must be 3 numbers (x, y, z)");
            return std::vector<double>(a.data(), a.data() + 3);
        };
        auto xy_of = [](const py::object& o, const char* what) {
            DoubleArray a = DoubleArray::ensure(o);
            if (!a) throw InputError(std::string(what) + ": xy must be an array of numbers");
            require_shape(a, "xy", 2);
            return a;
        };
        py::class_<HeightMap, std::shared_ptr<HeightMap>>(
            m, "HeightMap",
            "The stock as a height field: a grid of column tops over the stock's XY rectangle (spacing at\n"
            "most resolution, both ends included), lowered by the cutters swept over it; never below the\n"
            "stock bottom. Cut heights are never below the true swept surface and above it by < 1e-6 mm\n"
            "(exact for flat and ball cutters); the material between columns is not represented.\n"
            "Not safe to cut from two threads at once.")
            .def(py::init([corner](const py::object& lo_in, const py::object& hi_in, double resolution) {
                     auto lo = corner(lo_in, "min_corner"), hi = corner(hi_in, "max_corner");
                     return std::make_shared<HeightMap>(lo[0], lo[1], hi[0], hi[1], hi[2], lo[2], resolution);
                 }),
                 py::arg("min_corner"), py::arg("max_corner"), py::arg("resolution"),
                 "A full stock box from min_corner to max_corner (mm); resolution: largest column spacing (mm).")
            .def(
                "cut",
                [token_of](HeightMap& hm, const CutterShape& cutter, const py::object& paths_in, int threads,
                           const py::object& progress_cb, const py::object& cancel) {
                    std::vector<DoubleArray> keep;
                    if (py::isinstance<py::array>(paths_in)) {
                        keep.push_back(DoubleArray::ensure(paths_in));
                    } else {
                        for (const py::handle& h : paths_in) keep.push_back(DoubleArray::ensure(h));
                    }
                    std::vector<HeightMap::Path> paths;
                    for (std::size_t i = 0; i < keep.size(); ++i) {
                        if (!keep[i]) throw InputError("cut: path " + std::to_string(i) + " must be an array of numbers");
                        require_shape(keep[i], ("path " + std::to_string(i)).c_str(), 3);
                        paths.push_back({keep[i].data(), std::size_t(keep[i].shape(0))});
                    }
                    Progress progress;
                    run_with_progress(progress, progress_cb, token_of(cancel), [&]() {
                        hm.cut(cutter, paths, threads, &progress);
                        return 0;
                    });
                },
                py::arg("cutter"), py::arg("paths"), py::arg("threads") = 0, py::arg("progress") = py::none(),
                py::arg("cancel") = py::none(),
                "Lower the columns under the cutter while its tip moves linearly through each path: a (K, 3)\n"
                "array or a list of them (mm; one point: the cutter at rest). Any cutter kind (its profile).\n"
                "A cancelled cut leaves the map partly cut. Same bits at any thread count.")
            .def(
                "drop",
                [token_of, xy_of](const HeightMap& hm, const CutterShape& cutter, const py::object& xy_in, bool spread,
                                  int threads, const py::object& progress_cb, const py::object& cancel) {
                    DoubleArray xy = xy_of(xy_in, "drop");
                    std::size_t n = std::size_t(xy.shape(0));
                    py::array_t<double> out(static_cast<py::ssize_t>(n));
                    double* o = out.mutable_data();
                    const double* p = xy.data();
                    Progress progress;
                    run_with_progress(progress, progress_cb, token_of(cancel), [&]() {
                        hm.drop(cutter, p, n, o, threads, &progress, spread);
                        return 0;
                    });
                    return out;
                },
                py::arg("cutter"), py::arg("xy"), py::arg("spread") = false, py::arg("threads") = 0,
                py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
                "(K,) lowest tip heights at which the cutter at each (x, y) of xy (K, 2) touches no column:\n"
                "max over the columns within its radius of top - profile_height(distance); -inf where no\n"
                "column is within the radius. A tip at z there cuts drop - z deep into the map's material.\n"
                "spread=True takes each column's material to reach one spacing around it (in x and y), a\n"
                "safe bound where a wall may stand anywhere between two columns.")
            .def(
                "sample",
                [xy_of](const HeightMap& hm, const py::object& xy_in) {
                    DoubleArray xy = xy_of(xy_in, "sample");
                    py::array_t<double> out(xy.shape(0));
                    hm.sample(xy.data(), std::size_t(xy.shape(0)), out.mutable_data());
                    return out;
                },
                py::arg("xy"), "(K,) bilinear column heights at (K, 2) points (clamped to the rectangle).")
            .def_property(
                "heights",
                [](const HeightMap& hm) {
                    py::array_t<double> a({py::ssize_t(hm.ny()), py::ssize_t(hm.nx())});
                    std::copy(hm.heights().begin(), hm.heights().end(), a.mutable_data());
                    return a;
                },
                [](HeightMap& hm, const py::object& in) {
                    DoubleArray a = DoubleArray::ensure(in);
                    if (!a || a.ndim() != 2 || a.shape(0) != hm.ny() || a.shape(1) != hm.nx())
                        throw InputError("heights must have shape (" + std::to_string(hm.ny()) + ", " +
                                         std::to_string(hm.nx()) + ")");
                    const double* d = a.data();
                    for (std::size_t k = 0; k < hm.heights().size(); ++k) {
                        if (!std::isfinite(d[k])) throw InputError("heights: column " + std::to_string(k) + " is not finite");
                        hm.heights()[k] = std::clamp(d[k], hm.bottom(), hm.top());
                    }
                },
                "(ny, nx) column tops, row j at y[j], column i at x[i] (a copy); assigning clamps to the box.")
            .def_property_readonly("x", [](const HeightMap& hm) {
                py::array_t<double> a(hm.nx());
                for (int i = 0; i < hm.nx(); ++i) a.mutable_data()[i] = hm.x(i);
                return a;
            }, "(nx,) column x coordinates (mm).")
            .def_property_readonly("y", [](const HeightMap& hm) {
                py::array_t<double> a(hm.ny());
                for (int j = 0; j < hm.ny(); ++j) a.mutable_data()[j] = hm.y(j);
                return a;
            }, "(ny,) row y coordinates (mm).")
            .def_property_readonly("min_corner", [](const HeightMap& hm) { return py::make_tuple(hm.xmin(), hm.ymin(), hm.bottom()); })
            .def_property_readonly("max_corner", [](const HeightMap& hm) { return py::make_tuple(hm.xmax(), hm.ymax(), hm.top()); })
            .def("copy", [](const HeightMap& hm) { return std::make_shared<HeightMap>(hm); }, "An independent copy.")
            .def("__repr__", [](const HeightMap& hm) {
                return "<intaglio_native.HeightMap " + std::to_string(hm.nx()) + " x " + std::to_string(hm.ny()) + " columns>";
            });
    }
}
