// The one Python binding file of the engine: numpy arrays in, numpy arrays
// out. Long calls release the GIL, run on the engine's threads, report
// progress to an optional Python callback and stop on a CancelToken, a
// callback returning False, or Ctrl-C.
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
#include <string>
#include <thread>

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

#ifndef INTAGLIO_VERSION
#define INTAGLIO_VERSION "dev"
#endif

namespace {

// ==== support: arrays, cancellation, progress ====

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// A flag the UI thread sets to stop a running engine call.
struct CancelToken {
    std::shared_ptr<std::atomic<bool>> flag = std::make_shared<std::atomic<bool>>(false);
    void cancel() { flag->store(true); }
    void reset() { flag->store(false); }
    bool cancelled() const { return flag->load(); }
};

// Checks that `a` is (rows, cols) and names the argument when it is not.
void require_shape(const py::array& a, const char* name, py::ssize_t cols) {
    if (a.ndim() != 2 || a.shape(1) != cols) {
        std::string got = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) got += (i ? ", " : "") + std::to_string(a.shape(i));
        got += a.ndim() == 1 ? ",)" : ")";
        throw InputError(std::string(name) + " must have shape (N, " + std::to_string(cols) +
                         "), got " + got);
    }
}

// Runs work() without the GIL on a helper thread while this thread waits,
// calls progress(fraction) with the GIL every 100 ms, and cancels the work
// when the callback returns False, the token is set or Ctrl-C arrives.
template <class Work>
auto run_with_progress(Progress& progress, const py::object& callback,
                       const std::shared_ptr<CancelToken>& token, Work&& work) -> decltype(work()) {
    using Result = decltype(work());
    if (token) progress.attach_cancel_flag(token->flag);
    if (callback.is_none()) {
        py::gil_scoped_release release;
        return work();
    }
    std::future<Result> done;
    {
        py::gil_scoped_release release;
        done = std::async(std::launch::async, std::forward<Work>(work));
    }
    for (;;) {
        std::future_status status;
        {
            py::gil_scoped_release release;
            status = done.wait_for(std::chrono::milliseconds(100));
        }
        if (status == std::future_status::ready) break;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            py::object keep_going = callback(progress.fraction());
            if (!keep_going.is_none() && !keep_going.cast<bool>()) progress.cancel();
        } catch (...) {
            // Stop the worker before letting the Python error out.
            progress.cancel();
            py::gil_scoped_release release;
            done.wait();
            throw;
        }
    }
    callback(1.0);
    py::gil_scoped_release release;
    return done.get();
}

// Distinct C++ types so each shape is its own Python class deriving from Cutter.
struct FlatCutterPy : CutterShape {};
struct BallCutterPy : CutterShape {};
struct BullCutterPy : CutterShape {};
struct VCutterPy : CutterShape {};
struct TaperedBallCutterPy : CutterShape {};

}  // namespace

void bind_toolpath(py::module_& m);  // bind_toolpath.cpp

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
        .def_property_readonly("angle", [](const CutterShape& c) { return c.half_angle * 360.0 / 3.14159265358979323846; },
                               "Included angle in degrees (V; TAPERED: twice the taper per side; 0 otherwise).")
        .def_property_readonly("tip_radius",
                               [](const CutterShape& c) { return c.kind == CutterKind::TaperedBall ? c.corner_radius : 0.0; },
                               "TAPERED: radius of the tip ball (0 otherwise).")
        .def_property_readonly("taper_angle",
                               [](const CutterShape& c) {
                                   return c.kind == CutterKind::TaperedBall ? c.half_angle * 180.0 / 3.14159265358979323846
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

    // ==== voronoi ====
    {
        namespace vor = intaglio::voronoi;
        struct VoronoiPy {
            std::shared_ptr<vor::Diagram> d;
        };
        auto as_points = [](const py::object& o, const char* name, py::ssize_t& n) -> DoubleArray {
            if (o.is_none()) {
                n = 0;
                return DoubleArray(std::vector<py::ssize_t>{0, 2});
            }
            DoubleArray a = DoubleArray::ensure(o);
            if (!a) throw InputError(std::string("VoronoiDiagram: ") + name + " must be an array of numbers");
            return a;
        };
        auto vec_i64 = [](const std::vector<std::int64_t>& v) {
            py::array_t<std::int64_t> a(py::ssize_t(v.size()));
            std::copy(v.begin(), v.end(), a.mutable_data());
            return a;
        };
        auto edge_at = [](const vor::Diagram& d, py::ssize_t e, double t) -> std::pair<double, double> {
            const vor::Curve& c = d.e_curve[e];
            double u = vor::curve_param_at_clearance(c, d.e_u[2 * e], d.e_u[2 * e + 1], t);
            if (std::isnan(u)) return {NAN, NAN};
            Vec2 p = vor::curve_point(c, u);
            return {p.x, p.y};
        };
        py::class_<VoronoiPy>(m, "VoronoiDiagram",
                              "Voronoi diagram of points and non-crossing line segments (mm).\n\n"
                              "VoronoiDiagram(points=(P,2), segments=(S,2,2)). Segments may share end points\n"
                              "but must not cross, overlap or touch another segment's interior (ValueError\n"
                              "'segment i crosses segment j'); zero-length segments, NaN/inf and points on a\n"
                              "segment's interior are errors; points closer than 1e-12 of the extent are merged.\n\n"
                              "Vertices: .vertices (V,2), .clearance (V,), .vertex_kind (V,) (VORONOI_VERTEX_*).\n"
                              "Half-edges in twin pairs (twin = e ^ 1): .edge_origin (-1: from infinity),\n"
                              ".edge_twin, .edge_next, .edge_prev (counter-clockwise around .edge_face, the face\n"
                              "on the left; an unbounded face links the edge to infinity to the one back),\n"
                              ".edge_curve (VORONOI_CURVE_*), .edge_params (E,9) = o.x o.y d.x d.y n.x n.y a c0 c1,\n"
                              ".edge_u (E,2) curve parameter at origin/destination (+-inf at infinity),\n"
                              ".edge_clearance (E,2). Curves: LINE x=o+u d, clearance sqrt(a^2+u^2); PARABOLA\n"
                              "x=o+u d+c n, clearance c=(u^2+a^2)/(2a); LINEAR x=o+u d, clearance c0+c1 u.\n"
                              "Every edge is monotone in clearance (APEX vertices split the others).\n"
                              "Faces: .face_site_kind (VORONOI_SITE_POINT: input point .face_site_index;\n"
                              "SEGMENT: open segment; ENDPOINT: end .face_site_end (0/1) of segment index),\n"
                              ".face_edge (one boundary half-edge).")
            .def(py::init([as_points](const py::object& points, const py::object& segments, const py::object& progress,
                                      const py::object& cancel) {
                     py::ssize_t np = -1, ns = -1;
                     DoubleArray p = as_points(points, "points", np);
                     DoubleArray s = as_points(segments, "segments", ns);
                     if (np < 0) {
                         require_shape(p, "points", 2);
                         np = p.shape(0);
                     }
                     if (ns < 0) {
                         if (s.ndim() == 3 && s.shape(1) == 2 && s.shape(2) == 2) ns = s.shape(0);
                         else if (s.ndim() == 2 && s.shape(1) == 4) ns = s.shape(0);
                         else if (s.size() == 0) ns = 0;
                         else throw InputError("segments must have shape (S, 2, 2)");
                     }
                     std::shared_ptr<CancelToken> token;
                     if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
                     const double* pd = p.data();
                     const double* sd = s.data();
                     Progress prog;
                     auto d = std::make_shared<vor::Diagram>();
                     run_with_progress(prog, progress, token, [&]() {
                         *d = vor::build_voronoi(pd, std::size_t(np), sd, std::size_t(ns), &prog);
                         return 0;
                     });
                     return VoronoiPy{d};
                 }),
                 py::arg("points") = py::none(), py::arg("segments") = py::none(), py::arg("progress") = py::none(),
                 py::arg("cancel") = py::none())
            .def_property_readonly("vertices",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->vclear.size());
                                       py::array_t<double> a({n, py::ssize_t(2)});
                                       std::copy(v.d->vxy.begin(), v.d->vxy.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("clearance",
                                   [](const VoronoiPy& v) {
                                       py::array_t<double> a(py::ssize_t(v.d->vclear.size()));
                                       std::copy(v.d->vclear.begin(), v.d->vclear.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("vertex_kind",
                                   [](const VoronoiPy& v) {
                                       py::array_t<std::int8_t> a(py::ssize_t(v.d->vkind.size()));
                                       std::copy(v.d->vkind.begin(), v.d->vkind.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("edge_origin", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->e_origin); })
            .def_property_readonly("edge_next", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->e_next); })
            .def_property_readonly("edge_prev", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->e_prev); })
            .def_property_readonly("edge_face", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->e_face); })
            .def_property_readonly("edge_twin",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->e_origin.size());
                                       py::array_t<std::int64_t> a(n);
                                       for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = i ^ 1;
                                       return a;
                                   })
            .def_property_readonly("edge_curve",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->e_curve.size());
                                       py::array_t<std::int8_t> a(n);
                                       for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = v.d->e_curve[i].kind;
                                       return a;
                                   })
            .def_property_readonly("edge_params",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->e_curve.size());
                                       py::array_t<double> a({n, py::ssize_t(9)});
                                       double* o = a.mutable_data();
                                       for (py::ssize_t i = 0; i < n; ++i) {
                                           const vor::Curve& c = v.d->e_curve[i];
                                           double r[9] = {c.o.x, c.o.y, c.d.x, c.d.y, c.n.x, c.n.y, c.a, c.c0, c.c1};
                                           std::copy(r, r + 9, o + 9 * i);
                                       }
                                       return a;
                                   })
            .def_property_readonly("edge_u",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->e_curve.size());
                                       py::array_t<double> a({n, py::ssize_t(2)});
                                       std::copy(v.d->e_u.begin(), v.d->e_u.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("edge_clearance",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->e_curve.size());
                                       py::array_t<double> a({n, py::ssize_t(2)});
                                       double* o = a.mutable_data();
                                       for (py::ssize_t i = 0; i < 2 * n; ++i) {
                                           double u = v.d->e_u[i];
                                           o[i] = std::isfinite(u) ? vor::curve_clearance(v.d->e_curve[i / 2], u) : INFINITY;
                                       }
                                       return a;
                                   })
            .def_property_readonly("face_site_kind",
                                   [](const VoronoiPy& v) {
                                       py::array_t<std::int8_t> a(py::ssize_t(v.d->f_kind.size()));
                                       std::copy(v.d->f_kind.begin(), v.d->f_kind.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("face_site_index", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->f_index); })
            .def_property_readonly("face_site_end", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->f_end); })
            .def_property_readonly("face_edge", [vec_i64](const VoronoiPy& v) { return vec_i64(v.d->f_edge); })
            .def(
                "edge_point",
                [edge_at](const VoronoiPy& v, py::ssize_t e, double t) {
                    if (e < 0 || e >= py::ssize_t(v.d->e_curve.size()))
                        throw InputError("edge_point: edge " + std::to_string(e) + " out of range");
                    auto [x, y] = edge_at(*v.d, e, t);
                    py::array_t<double> a(2);
                    a.mutable_data()[0] = x;
                    a.mutable_data()[1] = y;
                    return a;
                },
                py::arg("edge"), py::arg("clearance"),
                "The point of half-edge `edge` at the given clearance (exact closed form), NaN if the\n"
                "edge does not reach it. On a constant-clearance edge (parallel segments) the middle.")
            .def(
                "edge_points_at",
                [edge_at](const VoronoiPy& v, double t) {
                    py::ssize_t n = py::ssize_t(v.d->e_curve.size());
                    py::array_t<double> a({n, py::ssize_t(2)});
                    double* o = a.mutable_data();
                    {
                        py::gil_scoped_release rel;
                        for (py::ssize_t i = 0; i < n; ++i) {
                            auto [x, y] = edge_at(*v.d, i, t);
                            o[2 * i] = x;
                            o[2 * i + 1] = y;
                        }
                    }
                    return a;
                },
                py::arg("clearance"), "edge_point for every half-edge at once: (E,2), NaN rows where not reached.")
            .def(
                "edge_polyline",
                [](const VoronoiPy& v, py::ssize_t e, int n, double far) {
                    if (e < 0 || e >= py::ssize_t(v.d->e_curve.size()))
                        throw InputError("edge_polyline: edge " + std::to_string(e) + " out of range");
                    if (n < 2) throw InputError("edge_polyline: n must be at least 2");
                    const vor::Curve& c = v.d->e_curve[e];
                    double u0 = v.d->e_u[2 * e], u1 = v.d->e_u[2 * e + 1];
                    if (!std::isfinite(u0)) u0 = u1 + (u0 > 0 ? far : -far);
                    if (!std::isfinite(u1)) u1 = u0 + (u1 > 0 ? far : -far);
                    py::array_t<double> a({py::ssize_t(n), py::ssize_t(2)});
                    for (int i = 0; i < n; ++i) {
                        double u = u0 + (u1 - u0) * double(i) / double(n - 1);
                        Vec2 p = vor::curve_point(c, u);
                        a.mutable_data()[2 * i] = p.x;
                        a.mutable_data()[2 * i + 1] = p.y;
                    }
                    return a;
                },
                py::arg("edge"), py::arg("n") = 17, py::arg("far") = 1000.0,
                "n points along half-edge `edge` from its origin to its destination, uniform in the\n"
                "curve parameter; an infinite end is cut `far` mm (of parameter) from the finite one.");
        m.attr("VORONOI_CURVE_LINE") = int(vor::CURVE_LINE);
        m.attr("VORONOI_CURVE_PARABOLA") = int(vor::CURVE_PARABOLA);
        m.attr("VORONOI_CURVE_LINEAR") = int(vor::CURVE_LINEAR);
        m.attr("VORONOI_VERTEX_REGULAR") = int(vor::VERTEX_REGULAR);
        m.attr("VORONOI_VERTEX_ENDPOINT") = int(vor::VERTEX_ENDPOINT);
        m.attr("VORONOI_VERTEX_APEX") = int(vor::VERTEX_APEX);
        m.attr("VORONOI_SITE_POINT") = int(vor::SITE_POINT);
        m.attr("VORONOI_SITE_SEGMENT") = int(vor::SITE_SEGMENT);
        m.attr("VORONOI_SITE_ENDPOINT") = int(vor::SITE_ENDPOINT);
    }

    // ==== offset ====
    {
        namespace off = intaglio::offset;
        auto parse_loops = [](const py::object& loops_in, const char* fn) {
            if (py::isinstance<py::array>(loops_in) || !py::isinstance<py::sequence>(loops_in))
                throw InputError(std::string(fn) + ": loops must be a list of (K, 2) arrays");
            std::vector<off::Loop> loops;
            py::sequence seq = loops_in.cast<py::sequence>();
            for (py::ssize_t i = 0; i < py::ssize_t(seq.size()); ++i) {
                DoubleArray a = DoubleArray::ensure(seq[i]);
                if (!a) throw InputError(std::string(fn) + ": loop " + std::to_string(i) + " is not an array of numbers");
                require_shape(a, ("loop " + std::to_string(i)).c_str(), 2);
                off::Loop L(std::size_t(a.shape(0)));
                const double* p = a.data();
                for (std::size_t k = 0; k < L.size(); ++k) L[k] = Vec2{p[2 * k], p[2 * k + 1]};
                loops.push_back(std::move(L));
            }
            if (loops.empty()) throw InputError(std::string(fn) + ": no loops given");
            return loops;
        };
        auto to_array2 = [](const std::vector<Vec2>& pts) {
            py::array_t<double> a({py::ssize_t(pts.size()), py::ssize_t(2)});
            double* o = a.mutable_data();
            for (std::size_t i = 0; i < pts.size(); ++i) { o[2 * i] = pts[i].x; o[2 * i + 1] = pts[i].y; }
            return a;
        };
        auto to_array3 = [](const std::vector<Vec3>& pts) {
            py::array_t<double> a({py::ssize_t(pts.size()), py::ssize_t(3)});
            double* o = a.mutable_data();
            for (std::size_t i = 0; i < pts.size(); ++i) { o[3 * i] = pts[i].x; o[3 * i + 1] = pts[i].y; o[3 * i + 2] = pts[i].z; }
            return a;
        };
        auto primitives = [](const off::OffsetLoop& L) {
            py::array_t<double> a({py::ssize_t(L.pieces.size()), py::ssize_t(8)});
            double* o = a.mutable_data();
            for (const off::Piece& p : L.pieces) {
                double row[8] = {double(p.kind), p.p0.x, p.p0.y, p.p1.x, p.p1.y,
                                 p.kind ? p.c.x : NAN, p.kind ? p.c.y : NAN, p.ccw ? 1.0 : 0.0};
                std::copy(row, row + 8, o);
                o += 8;
            }
            return a;
        };
        auto check_tol = [](double tol, const char* fn) {
            if (!(tol > 0) || !std::isfinite(tol))
                throw InputError(std::string(fn) + ": tolerance must be a positive number of mm");
        };
        auto build_region = [parse_loops](const py::object& loops, const py::object& progress_cb,
                                          const py::object& cancel, const char* fn) {
            std::vector<off::Loop> raw = parse_loops(loops, fn);
            std::shared_ptr<CancelToken> token;
            if (!cancel.is_none()) token = cancel.cast<std::shared_ptr<CancelToken>>();
            Progress progress;
            return run_with_progress(progress, progress_cb, token, [&]() {
                return std::make_shared<off::Region>(raw, &progress);
            });
        };
        m.def("prepare_outlines",
              [parse_loops, to_array2](const py::object& loops) {
                  off::PreparedOutlines p;
                  {
                      std::vector<off::Loop> raw = parse_loops(loops, "prepare_outlines");
                      py::gil_scoped_release release;
                      p = off::prepare_outlines(raw);
                  }
                  py::list out;
                  for (const auto& L : p.loops) out.append(to_array2(L));
                  auto vec = [](const std::vector<int>& v) {
                      py::array_t<std::int64_t> a(py::ssize_t(v.size()));
                      std::copy(v.begin(), v.end(), a.mutable_data());
                      return a;
                  };
                  return py::make_tuple(out, vec(p.depth), vec(p.parent), vec(p.source));
              },
              py::arg("loops"),
              "Clean and nest raw closed loops [(K, 2) float64 mm]: drops repeated points, zero-length\n"
              "segments, spikes and collinear points; raises ValueError naming the loop and the point where\n"
              "loops cross or touch. Returns (loops, depth, parent, source): the cleaned loops oriented with\n"
              "the material on their left (even depth: outer boundary, counter-clockwise; odd: hole,\n"
              "clockwise), each loop's nesting depth, the index of its innermost container (-1 if none) and\n"
              "the input loop it came from.");

        py::class_<off::Region, std::shared_ptr<off::Region>>(
            m, "OutlineRegion",
            "The even-odd region of closed outlines with its Voronoi diagram: offsets, pocket levels and\n"
            "V-carve paths all come from the same diagram (build it once, query many times).")
            .def(py::init([build_region](const py::object& loops, const py::object& progress, const py::object& cancel) {
                     return build_region(loops, progress, cancel, "OutlineRegion");
                 }),
                 py::arg("loops"), py::arg("progress") = py::none(), py::arg("cancel") = py::none())
            .def_property_readonly("loops", [to_array2](const off::Region& r) {
                py::list out;
                for (const auto& L : r.outlines().loops) out.append(to_array2(L));
                return out;
            }, "The prepared loops (material on the left).")
            .def_property_readonly("depth", [](const off::Region& r) { return r.outlines().depth; })
            .def_property_readonly("parent", [](const off::Region& r) { return r.outlines().parent; })
            .def_property_readonly("source", [](const off::Region& r) { return r.outlines().source; })
            .def_property_readonly("max_clearance", &off::Region::max_clearance,
                                   "The largest distance from the outline of a point of the material (mm).")
            .def("offset",
                 [check_tol, to_array2](const off::Region& r, double distance, double tolerance) {
                     check_tol(tolerance, "offset");
                     std::vector<std::vector<Vec2>> loops;
                     {
                         py::gil_scoped_release release;
                         for (const auto& L : r.offset(distance)) loops.push_back(off::Region::sample(L, tolerance));
                     }
                     py::list out;
                     for (const auto& L : loops) out.append(to_array2(L));
                     return out;
                 },
                 py::arg("distance"), py::arg("tolerance") = 0.01,
                 "Exact offset at `distance` mm into the material (negative: outward), sampled with chords\n"
                 "within `tolerance` of its arcs: a list of closed (L, 2) loops, region on the left.")
            .def("offset_primitives",
                 [primitives](const off::Region& r, double distance) {
                     std::vector<off::OffsetLoop> loops;
                     {
                         py::gil_scoped_release release;
                         loops = r.offset(distance);
                     }
                     py::list out;
                     for (const auto& L : loops) out.append(primitives(L));
                     return out;
                 },
                 py::arg("distance"),
                 "The offset as lines and arcs: per loop an (M, 8) array of rows (kind, x0, y0, x1, y1, cx, cy,\n"
                 "ccw): kind 0 a line, 1 an arc about (cx, cy) from (x0, y0) to (x1, y1), counter-clockwise\n"
                 "when ccw is 1 (less than a full turn); pieces follow each other end to start, loop closed.")
            .def("levels",
                 [check_tol, to_array2](const off::Region& r, const std::vector<double>& distances, double tolerance,
                                        int threads) {
                     check_tol(tolerance, "levels");
                     for (double d : distances)
                         if (!(d > 0) || !std::isfinite(d))
                             throw InputError("levels: distances must be positive, got " + std::to_string(d));
                     std::vector<off::LevelLoop> lv;
                     {
                         py::gil_scoped_release release;
                         lv = r.levels(distances, tolerance, threads);
                     }
                     py::list loops;
                     py::array_t<std::int64_t> level(py::ssize_t(lv.size())), comp(py::ssize_t(lv.size())),
                         parent(py::ssize_t(lv.size()));
                     py::array_t<double> local_max(py::ssize_t(lv.size()));
                     for (std::size_t i = 0; i < lv.size(); ++i) {
                         loops.append(to_array2(lv[i].points));
                         level.mutable_data()[i] = lv[i].level;
                         comp.mutable_data()[i] = lv[i].component;
                         parent.mutable_data()[i] = lv[i].parent;
                         local_max.mutable_data()[i] = lv[i].local_max;
                     }
                     return py::make_tuple(loops, level, comp, parent, local_max);
                 },
                 py::arg("distances"), py::arg("tolerance") = 0.01, py::arg("threads") = 0,
                 "Offsets at each of the distances (> 0) with their nesting: returns (loops, level, component,\n"
                 "parent, local_max). local_max[i]: the largest clearance in the region loop i bounds. level[i]: index of loop i's distance; component[i]: the counter-clockwise loop of\n"
                 "the same level whose region loop i bounds (itself when it is counter-clockwise); parent[i]:\n"
                 "the counter-clockwise loop of the previous level whose region contains loop i (-1 at level 0).")
            .def("medial_axis",
                 [check_tol, to_array3](const off::Region& r, double lo, double hi, double tolerance,
                                        double filter_angle) {
                     check_tol(tolerance, "medial_axis");
                     if (!(lo >= 0) || !(hi >= lo))
                         throw InputError("medial_axis: need 0 <= lo <= hi, got lo=" + std::to_string(lo) +
                                          " hi=" + std::to_string(hi));
                     if (!(filter_angle >= 0 && filter_angle < 90))
                         throw InputError("medial_axis: filter_angle must be in [0, 90) degrees");
                     off::VCarvePaths v;
                     {
                         py::gil_scoped_release release;
                         v = r.axis_chains(lo, hi, 1.0, tolerance, std::cos(filter_angle * 3.14159265358979323846 / 180.0),
                                           std::numeric_limits<double>::quiet_NaN());
                     }
                     py::list paths;
                     for (const auto& p : v.paths) paths.append(to_array3(p));
                     return py::make_tuple(paths, py::cast(v.closed));
                 },
                 py::arg("lo") = 0.0, py::arg("hi") = INFINITY, py::arg("tolerance") = 0.01,
                 py::arg("filter_angle") = 30.0,
                 "The medial axis inside the material where its clearance is in [lo, hi], as chains\n"
                 "(L, 3) of (x, y, clearance), closed ones repeating their first point; returns (paths, closed).\n"
                 "Axis edges between segments turning by less than filter_angle degrees are left out.")
            .def("vcarve",
                 [check_tol, to_array3](const off::Region& r, double angle, double max_depth, double tolerance,
                                        double filter_angle) {
                     check_tol(tolerance, "vcarve");
                     const double deg = 3.14159265358979323846 / 180.0;
                     off::VCarvePaths v;
                     {
                         py::gil_scoped_release release;
                         v = r.vcarve(0.5 * angle * deg, max_depth, tolerance, filter_angle * deg);
                     }
                     py::list paths;
                     for (const auto& p : v.paths) paths.append(to_array3(p));
                     return py::make_tuple(paths, py::cast(v.closed), v.floor_clearance);
                 },
                 py::arg("angle"), py::arg("max_depth") = INFINITY, py::arg("tolerance") = 0.01,
                 py::arg("filter_angle") = 30.0,
                 "V-bit paths of included angle `angle` (degrees) along the medial axis at\n"
                 "z = -clearance / tan(angle / 2), cut off at max_depth where the V-bit instead follows the\n"
                 "offset at r0 = max_depth * tan(angle / 2). Returns (paths, closed, r0): (L, 3) chains (closed\n"
                 "ones repeat their first point) and r0 (inf when nothing is clamped). Axis edges between\n"
                 "segments turning by less than filter_angle degrees are left out (see offset.hpp).");

        m.def("offset",
              [build_region, check_tol, to_array2](const py::object& loops, double distance, double tolerance) {
                  check_tol(tolerance, "offset");
                  auto r = build_region(loops, py::none(), py::none(), "offset");
                  std::vector<std::vector<Vec2>> out_loops;
                  {
                      py::gil_scoped_release release;
                      for (const auto& L : r->offset(distance)) out_loops.push_back(off::Region::sample(L, tolerance));
                  }
                  py::list out;
                  for (const auto& L : out_loops) out.append(to_array2(L));
                  return out;
              },
              py::arg("loops"), py::arg("distance"), py::arg("tolerance") = 0.01,
              "Exact offset of the even-odd region of closed loops [(K, 2) mm] at `distance` mm into the\n"
              "material (negative: outward), from its Voronoi diagram; sampled within `tolerance`.\n"
              "Returns closed (L, 2) loops with the offset region on their left.");
        m.def("offset_primitives",
              [build_region, primitives](const py::object& loops, double distance) {
                  auto r = build_region(loops, py::none(), py::none(), "offset_primitives");
                  std::vector<off::OffsetLoop> L;
                  {
                      py::gil_scoped_release release;
                      L = r->offset(distance);
                  }
                  py::list out;
                  for (const auto& l : L) out.append(primitives(l));
                  return out;
              },
              py::arg("loops"), py::arg("distance"),
              "Like offset(), as lines and arcs: per loop an (M, 8) array (kind, x0, y0, x1, y1, cx, cy, ccw).");
        m.def("vcarve",
              [build_region, check_tol, to_array3, to_array2](const py::object& loops, double angle, double max_depth,
                                                              double tolerance, double floor_tool_diameter,
                                                              double floor_stepover, double filter_angle,
                                                              const py::object& progress, const py::object& cancel) {
                  check_tol(tolerance, "vcarve");
                  if (!(angle > 0 && angle < 180))
                      throw InputError("vcarve: the V-bit included angle must be between 0 and 180 degrees");
                  if (!(floor_tool_diameter >= 0)) throw InputError("vcarve: floor_tool_diameter must be >= 0");
                  auto r = build_region(loops, progress, cancel, "vcarve");
                  const double deg = 3.14159265358979323846 / 180.0;
                  off::VCarvePaths v;
                  std::vector<off::LevelLoop> floor;
                  {
                      py::gil_scoped_release release;
                      v = r->vcarve(0.5 * angle * deg, max_depth, tolerance, filter_angle * deg);
                      if (std::isfinite(v.floor_clearance)) {
                          double step = floor_stepover > 0 ? floor_stepover
                                                           : std::max(floor_tool_diameter * 0.4, 4 * tolerance);
                          std::vector<double> ds;
                          for (double d = v.floor_clearance + 0.5 * floor_tool_diameter;
                               d < r->max_clearance() && ds.size() < 100000; d += step)
                              ds.push_back(d);
                          if (floor_tool_diameter == 0 && !ds.empty()) ds.erase(ds.begin());  // r0 is the V-bit's own pass
                          floor = r->levels(ds, tolerance);
                      }
                  }
                  py::list paths, floor_out;
                  for (const auto& p : v.paths) paths.append(to_array3(p));
                  for (const auto& L : floor) {
                      std::vector<Vec3> p3;
                      for (Vec2 q : L.points) p3.push_back({q.x, q.y, -max_depth});
                      if (!L.points.empty()) p3.push_back({L.points[0].x, L.points[0].y, -max_depth});
                      floor_out.append(to_array3(p3));
                  }
                  return py::make_tuple(paths, floor_out);
              },
              py::arg("loops"), py::arg("angle"), py::arg("max_depth") = INFINITY, py::arg("tolerance") = 0.01,
              py::arg("floor_tool_diameter") = 0.0, py::arg("floor_stepover") = 0.0, py::arg("filter_angle") = 30.0,
              py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
              "V-carve closed loops [(K, 2) mm] with a V-bit of included `angle` degrees: returns (paths, floor).\n"
              "paths: (L, 3) V-bit chains along the medial axis at z = -clearance / tan(angle / 2), cut off at\n"
              "max_depth where the V-bit instead follows the floor's edge (the offset at max_depth *\n"
              "tan(angle / 2)). floor: closed (L, 3) loops at z = -max_depth clearing the flat floor with a\n"
              "flat tool of floor_tool_diameter (0: the V-bit's tip) at floor_stepover (0: 40% of the tool\n"
              "diameter); empty when nothing is deeper than max_depth.");
    }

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

    bind_toolpath(m);
    (void)&run_with_progress<std::function<int()>>;
}
