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

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "common/errors.hpp"
#include "common/parallel.hpp"
#include "cutters/cutter.hpp"
#include "dropcutter/dropcutter.hpp"
#include "geometry/surface.hpp"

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

}  // namespace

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
            }
            return "?";
        })
        .def_property_readonly("diameter", [](const CutterShape& c) { return 2 * c.radius; })
        .def_property_readonly("radius", [](const CutterShape& c) { return c.radius; })
        .def_property_readonly("corner_radius", [](const CutterShape& c) { return c.corner_radius; })
        .def_property_readonly("angle", [](const CutterShape& c) { return c.half_angle * 360.0 / 3.14159265358979323846; },
                               "Included angle in degrees (V cutters; 0 otherwise).")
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

    // ==== dropcutter ====
    {
        // Shared by drop_cutter and drop_cutter_contacts.
        auto drop_call = [](const Surface& surface, const CutterShape& cutter, const py::array& xy_in, double floor,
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
            [drop_call](const Surface& surface, const CutterShape& cutter, const py::array& xy, double floor,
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
            [drop_call](const Surface& surface, const CutterShape& cutter, const py::array& xy, double floor,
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

    // ==== voronoi ====

    // ==== offset ====

    // ==== simulation ====

    (void)&run_with_progress<std::function<int()>>;
}
