// Bindings of the Voronoi diagram and the offsets and V-carve built on it: numpy arrays in and out, converting and calling only
// (bind_support.hpp for the shared pieces).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>

#include "bind_support.hpp"
#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"
#include "offset/offset.hpp"
#include "voronoi/voronoi.hpp"

using namespace intaglio;
using namespace intaglio::bindings;

void bind_voronoi(py::module_& m) {
    // ==== voronoi ====
    {
        namespace vor = intaglio::voronoi;
        struct VoronoiPy {
            std::shared_ptr<vor::Diagram> d;
            std::string log;         // BuildOptions::log (validate / trace_site)
            vor::BuildStats stats;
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
            const vor::Curve& c = d.curve(e);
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
                              ".face_edge (one boundary half-edge).\n\n"
                              "Developing the builder: validate=True checks the structure after every insertion\n"
                              "(raises naming the first insertion that breaks it); trace_site=k writes the decisions\n"
                              "made while inserting site k to .build_log; .build_stats counts the work. Neither\n"
                              "changes the diagram.")
            .def(py::init([as_points](const py::object& points, const py::object& segments, const py::object& progress,
                                      const py::object& cancel, bool validate, int trace_site) {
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
                     VoronoiPy out{std::make_shared<vor::Diagram>(), {}, {}};
                     vor::BuildOptions options;
                     options.validate = validate;
                     options.trace_site = trace_site;
                     options.log = &out.log;
                     options.stats = &out.stats;
                     run_with_progress(prog, progress, token, [&]() {
                         *out.d = vor::build_voronoi(pd, std::size_t(np), sd, std::size_t(ns), &prog, options);
                         return 0;
                     });
                     return out;
                 }),
                 py::arg("points") = py::none(), py::arg("segments") = py::none(), py::arg("progress") = py::none(),
                 py::arg("cancel") = py::none(), py::kw_only(), py::arg("validate") = false, py::arg("trace_site") = -1)
            .def_property_readonly("build_log", [](const VoronoiPy& v) { return v.log; })
            .def_property_readonly("build_stats",
                                   [](const VoronoiPy& v) {
                                       const vor::BuildStats& s = v.stats;
                                       py::dict r;
                                       r["walk_steps"] = s.walk_steps;
                                       r["vertex_tests"] = s.vertex_tests;
                                       r["region_vertices"] = s.region_vertices;
                                       r["largest_region"] = s.largest_region;
                                       r["cut_edges"] = s.cut_edges;
                                       r["solver_steps"] = s.solver_steps;
                                       r["vertex_slots"] = s.vertex_slots;
                                       r["half_edge_slots"] = s.half_edge_slots;
                                       r["seconds_prepare"] = s.seconds_prepare;
                                       r["seconds_points"] = s.seconds_points;
                                       r["seconds_segments"] = s.seconds_segments;
                                       r["seconds_output"] = s.seconds_output;
                                       return r;
                                   })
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
                                       py::ssize_t n = py::ssize_t(v.d->half_edges());
                                       py::array_t<std::int8_t> a(n);
                                       for (py::ssize_t i = 0; i < n; ++i) a.mutable_data()[i] = v.d->curve(i).kind;
                                       return a;
                                   })
            .def_property_readonly("edge_params",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->half_edges());
                                       py::array_t<double> a({n, py::ssize_t(9)});
                                       double* o = a.mutable_data();
                                       for (py::ssize_t i = 0; i < n; ++i) {
                                           const vor::Curve& c = v.d->curve(i);
                                           const Vec2 n = vor::curve_normal(c);
                                           double r[9] = {c.o.x, c.o.y, c.d.x, c.d.y, n.x, n.y, c.a, c.c0, c.c1};
                                           std::copy(r, r + 9, o + 9 * i);
                                       }
                                       return a;
                                   })
            .def_property_readonly("edge_u",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->half_edges());
                                       py::array_t<double> a({n, py::ssize_t(2)});
                                       std::copy(v.d->e_u.begin(), v.d->e_u.end(), a.mutable_data());
                                       return a;
                                   })
            .def_property_readonly("edge_clearance",
                                   [](const VoronoiPy& v) {
                                       py::ssize_t n = py::ssize_t(v.d->half_edges());
                                       py::array_t<double> a({n, py::ssize_t(2)});
                                       double* o = a.mutable_data();
                                       for (py::ssize_t i = 0; i < 2 * n; ++i) {
                                           double u = v.d->e_u[i];
                                           o[i] = std::isfinite(u) ? vor::curve_clearance(v.d->curve(i / 2), u) : INFINITY;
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
                    if (e < 0 || e >= py::ssize_t(v.d->half_edges()))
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
                    py::ssize_t n = py::ssize_t(v.d->half_edges());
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
                    if (e < 0 || e >= py::ssize_t(v.d->half_edges()))
                        throw InputError("edge_polyline: edge " + std::to_string(e) + " out of range");
                    if (n < 2) throw InputError("edge_polyline: n must be at least 2");
                    const vor::Curve& c = v.d->curve(e);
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
        constexpr double kDegree = std::numbers::pi / 180.0;
        // OutlineRegion.vcarve and the module-level vcarve: (paths, closed, r0)
        auto vcarve_result = [check_tol, to_array3](const off::Region& r, double angle, double max_depth,
                                                    double tolerance, double filter_angle) {
            check_tol(tolerance, "vcarve");
            off::VCarvePaths v;
            {
                py::gil_scoped_release release;
                v = r.vcarve(0.5 * angle * kDegree, max_depth, tolerance, filter_angle * kDegree);
            }
            py::list paths;
            for (const auto& p : v.paths) paths.append(to_array3(p));
            return py::make_tuple(paths, py::cast(v.closed), v.floor_clearance);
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
                         v = r.axis_chains(lo, hi, 1.0, tolerance, std::cos(filter_angle * kDegree),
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
                 [vcarve_result](const off::Region& r, double angle, double max_depth, double tolerance,
                                 double filter_angle) {
                     return vcarve_result(r, angle, max_depth, tolerance, filter_angle);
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
              [build_region, vcarve_result](const py::object& loops, double angle, double max_depth, double tolerance,
                                            double filter_angle, const py::object& progress,
                                            const py::object& cancel) {
                  auto r = build_region(loops, progress, cancel, "vcarve");
                  return vcarve_result(*r, angle, max_depth, tolerance, filter_angle);
              },
              py::arg("loops"), py::arg("angle"), py::arg("max_depth") = INFINITY, py::arg("tolerance") = 0.01,
              py::arg("filter_angle") = 30.0, py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
              "OutlineRegion(loops, progress, cancel).vcarve(angle, max_depth, tolerance, filter_angle): the\n"
              "V-bit chains of closed loops [(K, 2) mm], returns (paths, closed, r0). The floor deeper than\n"
              "max_depth (clearance over r0) is left to plan: cam.vcarve clears it.");
    }
}
