// The engine's Python module: numpy arrays in, numpy arrays out. This file
// holds the module, its common pieces, the surface, cutters, drop-cutter and
// waterline; the Voronoi diagram and offsets, the simulation and the height
// map, and arc fitting have their own bind_*.cpp (shared parts:
// bind_support.hpp). Long calls release the GIL, run on the engine's
// threads, report progress to an optional Python callback and stop on a
// CancelToken, a callback returning False, or Ctrl-C.
//
// Sections, one per subsystem, each marked "// ==== name ====".
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <thread>

#include "bind_support.hpp"
#include "common/errors.hpp"
#include "common/parallel.hpp"
#include "cutters/cutter.hpp"
#include "dropcutter/dropcutter.hpp"
#include "geometry/surface.hpp"
#include "simulation/heightmap.hpp"
#include "simulation/stock.hpp"
#include "voronoi/voronoi.hpp"
#include "offset/offset.hpp"
#include "waterline/push_cutter.hpp"
#include "waterline/waterline.hpp"

namespace py = pybind11;
using namespace intaglio;
using namespace intaglio::bindings;

#ifndef INTAGLIO_VERSION
#define INTAGLIO_VERSION "dev"
#endif

namespace {

// Distinct C++ types so each shape is its own Python class deriving from Cutter.
struct FlatCutterPy : CutterShape {};
struct BallCutterPy : CutterShape {};
struct BullCutterPy : CutterShape {};
struct VCutterPy : CutterShape {};
struct TaperedBallCutterPy : CutterShape {};

}  // namespace

void bind_toolpath(py::module_& m);    // bind_toolpath.cpp
void bind_voronoi(py::module_& m);     // bind_voronoi.cpp (and offsets)
void bind_simulation(py::module_& m);  // bind_simulation.cpp (and the height map)

PYBIND11_MODULE(intaglio_native, m) {
    m.doc() = "Intaglio's CAM engine: millimetres, float64 arrays, GIL released on long calls.";
    m.attr("__version__") = INTAGLIO_VERSION;

    static py::exception<Cancelled> cancelled_exc(m, "Cancelled", PyExc_RuntimeError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const InputError& e) {
            PyErr_SetString(PyExc_ValueError, e.what());
        } catch (const Cancelled& e) {
            PyErr_SetString(cancelled_exc.ptr(), "the engine call was cancelled");
        }
    });

    m.def("thread_count", &resolve_thread_count, py::arg("threads") = 0,
          "The worker threads a call with threads=N uses (0 = all cores).");

    py::class_<CancelToken, std::shared_ptr<CancelToken>>(m, "CancelToken",
                                                          "Set from any thread to stop a running engine call.")
        .def(py::init<>())
        .def("cancel", &CancelToken::cancel)
        .def("reset", &CancelToken::reset)
        .def_property_readonly("cancelled", &CancelToken::cancelled);

    // ==== geometry: Surface ====
    py::class_<Surface, std::shared_ptr<Surface>>(m, "Surface",
                                                  "A validated triangle mesh (mm) with its spatial index.")
        .def(py::init([](const py::array& vertices_in, const py::array& triangles_in) {
                 DoubleArray vertices = DoubleArray::ensure(vertices_in);
                 if (!vertices) throw InputError("vertices must be an array of numbers");
                 py::array tri_any = py::array::ensure(triangles_in);
                 if (!tri_any) throw InputError("triangles must be an array of integers");
                 if (tri_any.size() > 0 && !py::isinstance<py::array_t<std::int64_t>>(tri_any) &&
                     !(tri_any.dtype().kind() == 'i' || tri_any.dtype().kind() == 'u'))
                     throw InputError("triangles must be integer vertex indices, got dtype " +
                                      std::string(py::str(tri_any.dtype())));
                 IndexArray triangles = IndexArray::ensure(tri_any);
                 require_shape(vertices, "vertices", 3);
                 require_shape(triangles, "triangles", 3);
                 const double* v = vertices.data();
                 const std::int64_t* t = triangles.data();
                 std::size_t nv = std::size_t(vertices.shape(0)), nt = std::size_t(triangles.shape(0));
                 py::gil_scoped_release release;
                 return std::make_shared<Surface>(v, nv, t, nt);
             }),
             py::arg("vertices"), py::arg("triangles"),
             "vertices (N,3) float64 in mm, triangles (M,3) integer indices. NaN/inf coordinates and\n"
             "out-of-range indices raise ValueError; degenerate triangles are skipped and counted.")
        .def_property_readonly("vertex_count", &Surface::vertex_count)
        .def_property_readonly("triangle_count", [](const Surface& s) { return s.triangles().size(); },
                               "Usable (non-degenerate) triangles.")
        .def_property_readonly("input_triangle_count", &Surface::input_triangle_count)
        .def_property_readonly("degenerate_count", &Surface::degenerate_count,
                               "Triangles skipped because they have repeated corners or zero area.")
        .def_property_readonly("bounds",
                               [](const Surface& s) {
                                   py::array_t<double> out({2, 3});
                                   auto r = out.mutable_unchecked<2>();
                                   const Box3& b = s.bounds();
                                   if (b.empty()) {
                                       for (int i = 0; i < 2; ++i)
                                           for (int j = 0; j < 3; ++j) r(i, j) = NAN;
                                   } else {
                                       r(0, 0) = b.lo.x; r(0, 1) = b.lo.y; r(0, 2) = b.lo.z;
                                       r(1, 0) = b.hi.x; r(1, 1) = b.hi.y; r(1, 2) = b.hi.z;
                                   }
                                   return out;
                               },
                               "[[xmin, ymin, zmin], [xmax, ymax, zmax]] of the usable triangles (NaN if none).")
        .def("__repr__", [](const Surface& s) {
            return "<intaglio_native.Surface " + std::to_string(s.triangles().size()) + " triangles, " +
                   std::to_string(s.degenerate_count()) + " degenerate skipped>";
        });

    // ==== cutters ====
    // One Python class per shape over the same CutterShape, so isinstance()
    // reads naturally; the engine functions accept any of them as Cutter.
    py::class_<CutterShape>(m, "Cutter", "A cutter profile (mm); tip at height 0.")
        .def_property_readonly("kind", [](const CutterShape& c) {
            switch (c.kind) {
                case CutterKind::Flat: return "FLAT";
                case CutterKind::Ball: return "BALL";
                case CutterKind::Bull: return "BULL";
                case CutterKind::V: return "V";
                case CutterKind::TaperedBall: return "TAPERED";
            }
            return "?";
        })
        .def_property_readonly("diameter", [](const CutterShape& c) { return 2 * c.radius; })
        .def_property_readonly("radius", [](const CutterShape& c) { return c.radius; })
        .def_property_readonly("corner_radius", [](const CutterShape& c) { return c.corner_radius; },
                               "Corner radius (BALL: the radius; TAPERED: the tip radius).")
        .def_property_readonly("angle", [](const CutterShape& c) { return c.half_angle * 360.0 / std::numbers::pi; },
                               "Included angle in degrees (V; TAPERED: twice the taper per side; 0 otherwise).")
        .def_property_readonly("tip_radius",
                               [](const CutterShape& c) { return c.kind == CutterKind::TaperedBall ? c.corner_radius : 0.0; },
                               "TAPERED: radius of the tip ball (0 otherwise).")
        .def_property_readonly("taper_angle",
                               [](const CutterShape& c) {
                                   return c.kind == CutterKind::TaperedBall ? c.half_angle * 180.0 / std::numbers::pi
                                                                            : 0.0;
                               },
                               "TAPERED: taper per side in degrees, flank to tool axis (0 otherwise).")
        .def_property_readonly("length", [](const CutterShape& c) { return c.length; })
        .def("profile_height", &CutterShape::profile_height, py::arg("distance"),
             "Height above the tip of the cutter surface at a distance from the axis.")
        .def("__repr__", [](const CutterShape& c) {
            return std::string("<intaglio_native.") + c.name() + " d=" + std::to_string(2 * c.radius) + ">";
        });
    py::class_<FlatCutterPy, CutterShape>(m, "FlatCutter", "Square end mill.")
        .def(py::init([](double diameter, double length) { return FlatCutterPy{make_flat_cutter(diameter, length)}; }),
             py::arg("diameter"), py::arg("length"));
    py::class_<BallCutterPy, CutterShape>(m, "BallCutter", "Ball-nose end mill.")
        .def(py::init([](double diameter, double length) { return BallCutterPy{make_ball_cutter(diameter, length)}; }),
             py::arg("diameter"), py::arg("length"));
    py::class_<BullCutterPy, CutterShape>(m, "BullCutter", "Toroidal (bull-nose) end mill with a corner radius.")
        .def(py::init([](double diameter, double corner_radius, double length) {
                 return BullCutterPy{make_bull_cutter(diameter, corner_radius, length)};
             }),
             py::arg("diameter"), py::arg("corner_radius"), py::arg("length"));
    py::class_<VCutterPy, CutterShape>(m, "VCutter", "V-bit; angle is the included angle in degrees.")
        .def(py::init([](double diameter, double angle, double length) {
                 return VCutterPy{make_v_cutter(diameter, angle, length)};
             }),
             py::arg("diameter"), py::arg("angle"), py::arg("length"));
    py::class_<TaperedBallCutterPy, CutterShape>(
        m, "TaperedBallCutter",
        "Tapered ball nose: a tip ball of tip_radius and a tangent cone whose flank leans taper_angle\n"
        "degrees (per side, from the tool axis) outwards up to diameter, the largest cutting diameter\n"
        "where the cone meets the shank (> 2 tip_radius).")
        .def(py::init([](double diameter, double tip_radius, double taper_angle, double length) {
                 return TaperedBallCutterPy{make_tapered_ball_cutter(diameter, tip_radius, taper_angle, length)};
             }),
             py::arg("diameter"), py::arg("tip_radius"), py::arg("taper_angle"), py::arg("length"));

    // ==== dropcutter ====
    {
        // Shared by drop_cutter and drop_cutter_contacts.
        auto drop_call = [](const Surface& surface, const CutterShape& cutter, const py::object& xy_in, double floor,
                            int threads, const py::object& progress_cb, const py::object& cancel, bool contacts) {
            DoubleArray xy = DoubleArray::ensure(xy_in);
            if (!xy) throw InputError("drop_cutter: xy must be an array of numbers");
            require_shape(xy, "xy", 2);
            std::shared_ptr<CancelToken> token;
            if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
            const py::ssize_t n = xy.shape(0);
            py::array_t<double> z(n);
            py::array_t<double> cc = contacts ? py::array_t<double>({n, py::ssize_t(3)}) : py::array_t<double>();
            py::array_t<std::int8_t> kind = contacts ? py::array_t<std::int8_t>(n) : py::array_t<std::int8_t>();
            DropCutterOutput out;
            out.z = z.mutable_data();
            if (contacts) {
                out.contact = cc.mutable_data();
                out.kind = kind.mutable_data();
            }
            const double* p = xy.data();
            Progress progress;
            run_with_progress(progress, progress_cb, token, [&]() {
                drop_cutter(surface, cutter, p, std::size_t(n), floor, threads, &progress, out);
                return 0;
            });
            if (contacts) return py::object(py::make_tuple(z, cc, kind));
            return py::object(z);
        };
        m.def(
            "drop_cutter",
            [drop_call](const Surface& surface, const CutterShape& cutter, const py::object& xy, double floor,
                        int threads, const py::object& progress, const py::object& cancel) {
                return drop_call(surface, cutter, xy, floor, threads, progress, cancel, false);
            },
            py::arg("surface"), py::arg("cutter"), py::arg("xy"), py::arg("floor") = -INFINITY, py::arg("threads") = 0,
            py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
            "Drop the cutter along -Z at each (x, y) of xy (K, 2) onto the surface; returns the (K,) tip\n"
            "heights in mm. floor is a level plane under everything: where the surface does not hold the\n"
            "cutter above it the tip rests at floor (-inf: no floor, -inf is returned where nothing is under\n"
            "the cutter). The cutter is its profile up to radius R and a cylinder of radius R above it, so\n"
            "the cutter length never changes a drop. threads=0 uses all cores; progress(fraction) may return\n"
            "False to cancel; cancel is a CancelToken. Same bits at any thread count.");
        m.def(
            "drop_cutter_contacts",
            [drop_call](const Surface& surface, const CutterShape& cutter, const py::object& xy, double floor,
                        int threads, const py::object& progress, const py::object& cancel) {
                return drop_call(surface, cutter, xy, floor, threads, progress, cancel, true);
            },
            py::arg("surface"), py::arg("cutter"), py::arg("xy"), py::arg("floor") = -INFINITY, py::arg("threads") = 0,
            py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
            "Like drop_cutter, and also the contacts: returns (z (K,), contact_points (K, 3), kinds (K,) int8).\n"
            "kinds: 0 none (nothing above the floor; contact point NaN), 1 a triangle vertex, 2 a facet\n"
            "(triangle inside), 3 an edge (inside), 4 shaft: the rim where the cutting profile meets the\n"
            "cylindrical body (a V cutter on a facet or edge steeper than its cone).");
        m.attr("CONTACT_NONE") = 0;
        m.attr("CONTACT_VERTEX") = 1;
        m.attr("CONTACT_FACET") = 2;
        m.attr("CONTACT_EDGE") = 3;
        m.attr("CONTACT_SHAFT") = 4;
    }

    // ==== waterline ====
    {
        m.def(
            "waterline",
            [](const Surface& surface, const CutterShape& cutter, double z, double sampling, double tolerance,
               int threads, const py::object& progress_cb, const py::object& cancel) {
                std::shared_ptr<CancelToken> token;
                if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
                Progress progress;
                auto loops = run_with_progress(progress, progress_cb, token, [&]() {
                    return waterline::waterline_loops(surface, cutter, z, sampling, tolerance, threads, &progress);
                });
                py::list out;
                for (const auto& loop : loops) {
                    py::array_t<double> a({py::ssize_t(loop.size()), py::ssize_t(3)});
                    auto r = a.mutable_unchecked<2>();
                    for (std::size_t k = 0; k < loop.size(); ++k) {
                        r(py::ssize_t(k), 0) = loop[k].x;
                        r(py::ssize_t(k), 1) = loop[k].y;
                        r(py::ssize_t(k), 2) = z;
                    }
                    out.append(a);
                }
                return out;
            },
            py::arg("surface"), py::arg("cutter"), py::arg("z"), py::arg("sampling"), py::arg("tolerance") = 0.01,
            py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
            "Waterline loops of the cutter with its tip at height z (mm): a list of (L, 3) float64 arrays of\n"
            "tip positions, each a closed loop (first point not repeated), simple, no two crossing. Loops run\n"
            "counter-clockwise around the regions the cutter must stay out of (the drop-cutter height there\n"
            "is above z) and clockwise around holes in them. sampling: spacing of the initial X and Y fibers;\n"
            "tolerance: the chord error the adaptive refinement aims for (fibers are inserted down to\n"
            "max(tolerance, sampling/64) apart). threads=0 uses all cores; progress(fraction) may return\n"
            "False to cancel; cancel is a CancelToken. Same result at any thread count.");
        m.def(
            "waterline_stats",
            [](const Surface& surface, const CutterShape& cutter, double z, double sampling, double tolerance,
               int threads) {
                waterline::WaterlineStats st;
                {
                    py::gil_scoped_release release;
                    waterline::waterline_loops(surface, cutter, z, sampling, tolerance, threads, nullptr, &st);
                }
                py::dict d;
                d["x_fibers"] = st.x_fibers;
                d["y_fibers"] = st.y_fibers;
                d["rounds"] = st.rounds;
                d["node_disagreements"] = st.node_disagreements;
                d["dropped_pairs"] = st.dropped_pairs;
                d["broken_chains"] = st.broken_chains;
                return d;
            },
            py::arg("surface"), py::arg("cutter"), py::arg("z"), py::arg("sampling"), py::arg("tolerance") = 0.01,
            py::arg("threads") = 0,
            "Diagnostics of a waterline call: fiber counts of the final grid, refinement rounds, grid nodes\n"
            "where X and Y fibers disagreed by rounding, crossing pairs dropped at the finest spacing,\n"
            "chains of chords that failed to close (never expected; such a chain would be left out).");
        m.def(
            "waterline_fiber",
            [](const Surface& surface, const CutterShape& cutter, double z, const std::string& axis,
               double coordinate) {
                if (axis != "X" && axis != "Y" && axis != "x" && axis != "y")
                    throw InputError("waterline_fiber: axis must be 'X' or 'Y', got '" + axis + "'");
                if (!std::isfinite(z) || !std::isfinite(coordinate))
                    throw InputError("waterline_fiber: z and coordinate must be finite");
                std::vector<waterline::Interval> iv;
                {
                    py::gil_scoped_release release;
                    iv = waterline::fiber_intervals(
                        surface, cutter, (axis == "X" || axis == "x") ? waterline::FiberAxis::X : waterline::FiberAxis::Y,
                        coordinate, z);
                }
                py::array_t<double> a({py::ssize_t(iv.size()), py::ssize_t(2)});
                auto r = a.mutable_unchecked<2>();
                for (std::size_t k = 0; k < iv.size(); ++k) {
                    r(py::ssize_t(k), 0) = iv[k].lo;
                    r(py::ssize_t(k), 1) = iv[k].hi;
                }
                return a;
            },
            py::arg("surface"), py::arg("cutter"), py::arg("z"), py::arg("axis"), py::arg("coordinate"),
            "Push-cutter along one fiber: axis 'X' is the line y = coordinate, 'Y' the line x = coordinate,\n"
            "at tip height z. Returns (K, 2) sorted disjoint intervals [lo, hi] of the fiber where the cutter\n"
            "would cut into the surface (drop-cutter height above z).");
    }

    bind_voronoi(m);
    bind_simulation(m);
    bind_toolpath(m);
}
