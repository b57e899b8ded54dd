"""The demo job, run by `make demo`.

Installs the built extension zip into a fresh, temporary Blender user folder
(so the engine comes from the zip's own wheel), builds a scene with a
generated relief and two text objects on a 12 mm slab, and machines them as a
carver would: 3D roughing with a 6 mm flat end mill, the finish with a 3 mm
ball nose (in layers where the roughing left more than its depth of cut), a
pencil pass along the vein's crease and a rest pass where the ball could not
reach, both with a tapered ball nose, then the
lettering (pocket, profile with tabs, V-carve with a flat floor tool). All
through the add-on's operators; writes demo.blend, demo.ngc and demo.png (the
export's report gives the estimated machining time; bench/bench_relief_job.py
compares the relief's rough + finish with a raster-only job).

    python examples/demo.py --zip dist/intaglio-0.1.0.zip --out out
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


def relief_arrays(size_x=100.0, size_y=80.0, step=0.5, depth=8.0, vein=1.0):
    """A relief below z = 0: ripples, a dome and a ridge, and a vein: a V-groove `vein` mm deep
    and 3 mm wide winding across the dome (a crease no ball nose reaches the bottom of) (mm)."""
    import numpy as np

    nx, ny = int(size_x / step) + 1, int(size_y / step) + 1
    x = np.linspace(0.0, size_x, nx)
    y = np.linspace(0.0, size_y, ny)
    X, Y = np.meshgrid(x, y, indexing="xy")
    cx, cy = size_x * 0.5, size_y * 0.5
    r = np.hypot(X - cx, Y - cy)
    dome = np.exp(-((r / (0.25 * size_x)) ** 2))
    ripples = 0.15 * np.cos(r / 3.0) * np.exp(-r / (0.4 * size_x))
    ridge = 0.35 * np.exp(-(((X - 0.8 * size_x) / 6.0) ** 2)) * np.sin(math.pi * Y / size_y)
    Z = -depth + depth * np.clip(dome + ripples + ridge, 0.0, 1.0) * 0.9
    x0, x1 = 0.2 * size_x, 0.7 * size_x
    course = cy + 0.15 * size_y * np.sin(2.0 * math.pi * (X - x0) / (0.6 * size_x))
    fade = np.clip(np.minimum(X - x0, x1 - X) / 5.0, 0.0, 1.0)  # the vein runs out over 5 mm
    Z = np.maximum(Z - vein * fade * np.clip(1.0 - np.abs(Y - course) / 1.5, 0.0, None), -depth)
    verts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    return verts, tris


def mesh_object(bpy, name, verts, tris):
    import numpy as np

    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.loops.add(3 * len(tris))
    mesh.loops.foreach_set("vertex_index", tris.ravel())
    mesh.polygons.add(len(tris))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(tris), 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


# The slab the relief is carved from (mm): the relief's background is 8 mm deep, the
# lettering sits on the slab's top beside it.
STOCK_CORNER = (-6.0, -40.0, -12.0)
STOCK_SIZE = (112.0, 126.0, 12.0)
# Where the roughing tool's centre may go: the relief's footprint and 3 mm around it
# (the tool cuts 3 mm further), so the lettering's part of the slab stays whole.
RELIEF_BOUNDARY = ((-3.0, -3.0), (103.0, -3.0), (103.0, 83.0), (-3.0, 83.0))


def boundary_object(bpy, name, corners):
    """A closed poly curve through `corners` (mm, XY), hidden in renders."""
    curve = bpy.data.curves.new(name, "CURVE")
    spline = curve.splines.new("POLY")
    spline.points.add(len(corners) - 1)
    for point, (x, y) in zip(spline.points, corners):
        point.co = (x, y, 0.0, 1.0)
    spline.use_cyclic_u = True
    obj = bpy.data.objects.new(name, curve)
    obj.hide_render = True
    bpy.context.scene.collection.objects.link(obj)
    return obj


def build_scene(bpy):
    scene = bpy.context.scene
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 0.001  # 1 Blender unit = 1 mm, as CNC users like it
    scene.unit_settings.length_unit = "MILLIMETERS"
    relief = mesh_object(bpy, "Relief", *relief_arrays())
    bpy.ops.object.text_add(location=(0.0, -30.0, 0.0))
    lettering = bpy.context.active_object
    lettering.name = "Lettering"
    lettering.data.body = "Intaglio"
    lettering.data.size = 14.0
    bpy.ops.object.text_add(location=(70.0, -32.0, 0.0))
    plaque = bpy.context.active_object
    plaque.name = "Plaque"
    plaque.data.body = "O8"
    plaque.data.size = 20.0
    boundary_object(bpy, "Relief boundary", RELIEF_BOUNDARY)
    return relief, lettering, plaque


# The tool library: (kind, name, tool number, diameter, other settings).
DEMO_TOOLS = (
    ("FLAT", "Flat 6 mm", 1, 6.0, dict(feed=1500.0, plunge_feed=400.0)),
    ("BALL", "Ball 3 mm", 2, 3.0, dict(feed=1200.0)),
    ("TAPERED", "Tapered 0.5 mm", 3, 3.175, dict(tip_radius=0.25, taper_angle=5.0, feed=900.0, plunge_feed=250.0)),
    ("V", "V-bit 60", 4, 12.0, dict(angle=60.0)),
    ("FLAT", "Flat 1 mm", 5, 1.0, dict(feed=600.0, plunge_feed=200.0)),
)
# The job, in machining order: (kind, source, tool, parameters). A kind the build lacks is skipped.
DEMO_OPERATIONS = (
    ("ROUGHING", "relief", "Flat 6 mm", dict(rough_stepdown=2.0, rough_stepover=2.4, rough_stock_to_leave=0.5,
                                             sampling=0.5)),
    ("RASTER", "relief", "Ball 3 mm", dict(stepover=0.6, sampling=0.3)),
    ("PENCIL", "relief", "Tapered 0.5 mm", dict()),
    ("REST", "relief", "Tapered 0.5 mm", dict(stepover=0.3, sampling=0.25, rest_threshold=0.1)),
    ("POCKET", "plaque", "Flat 1 mm", dict(stepover=0.4, depth=1.0)),
    ("PROFILE", "plaque", "Flat 1 mm", dict(profile_side="OUTSIDE", depth=1.5, stepdown_2d=0.75, tabs=2,
                                            tab_width=2.0)),
    ("VCARVE", "lettering", "V-bit 60", dict(max_depth=1.0, stepover=0.4, floor_tool_name="Flat 1 mm")),
)


def setup_job(bpy, relief, lettering, plaque):
    from batch_job import add_operation, add_tool

    job = bpy.context.scene.intaglio
    job.stock_mode = "EXPLICIT"
    job.stock_origin, job.stock_size = STOCK_CORNER, STOCK_SIZE
    job.stock_margin = 3.0
    # Ramp into every pass that does not enter from the air; 3 mm above its start is above
    # whatever stock the earlier operations left there (layered finishes and rest passes
    # know that stock, and ramp from just above it instead).
    job.entry, job.ramp_angle, job.ramp_height = "RAMP", 5.0, 3.0
    for kind, name, number, diameter, extra in DEMO_TOOLS:
        add_tool(bpy, kind, name, number, diameter, **extra)
    sources = {"relief": relief, "lettering": lettering, "plaque": plaque}
    planned = []
    for kind_id, source, tool_name, params in DEMO_OPERATIONS:
        op = add_operation(bpy, kind_id, [sources[source]], tool_name, **params)
        if op is None:
            continue
        if kind_id == "ROUGHING":
            op.boundary = bpy.data.objects["Relief boundary"]
        planned.append(op.name)
    return planned


def render(bpy, out_png: Path):
    import time

    import numpy as np

    scene = bpy.context.scene
    palette = [(0.85, 0.2, 0.1, 1.0), (0.1, 0.45, 0.85, 1.0), (0.15, 0.65, 0.25, 1.0), (0.8, 0.55, 0.05, 1.0),
               (0.6, 0.2, 0.7, 1.0), (0.05, 0.6, 0.6, 1.0), (0.3, 0.3, 0.3, 1.0)]
    toolpaths = bpy.data.collections["Toolpaths"].objects if "Toolpaths" in bpy.data.collections else []
    for i, obj in enumerate(toolpaths):
        obj.data.bevel_depth = 0.06  # give the curves thickness so the render shows them
        obj.color = palette[i % len(palette)]
    # The rapids and retracts (hidden from renders in a user's file) in one colour no toolpath has.
    rapids = bpy.data.collections["Rapids"].objects if "Rapids" in bpy.data.collections else []
    for obj in rapids:
        obj.hide_render = False
        obj.data.bevel_depth = 0.02  # thinner than the cuts: a raster's retracts would hide the relief
        obj.color = (1.0, 0.9, 0.0, 1.0)
    bpy.data.objects["Relief"].color = (0.75, 0.72, 0.65, 1.0)
    for name in ("Lettering", "Plaque"):  # the text's own toolpaths show its shapes; the solid letters would hide them
        bpy.data.objects[name].hide_render = True
    pts = np.array([o.matrix_world @ __import__("mathutils").Vector(c) for o in scene.objects
                    if o.type in {"MESH", "FONT"} for c in o.bound_box])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    cam_data = bpy.data.cameras.new("Demo camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = float(max(hi[0] - lo[0], (hi[1] - lo[1]) * 4.0 / 3.0)) * 1.1
    cam_data.clip_end = 10000.0
    cam = bpy.data.objects.new("Demo camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (centre[0], centre[1] - 110.0, 240.0)
    cam.rotation_euler = (math.radians(25.0), 0.0, 0.0)
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "OBJECT"
    scene.render.resolution_x, scene.render.resolution_y = 1200, 900
    scene.render.filepath = str(out_png)
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    print(f"demo: the render took {time.perf_counter() - start:.1f} s")


def simulate(bpy, method: str, stock_out: Path | None, kinds: set[str] | None = None):
    """Simulate the job's operations (those of `kinds` only, if given) with `method` (FAST or
    EXACT); prints a summary line and, with stock_out, saves the stock mesh as it is in Blender."""
    import time

    import numpy as np

    job = bpy.context.scene.intaglio
    job.sim_method, job.sim_resolution, job.sim_simplify, job.sim_scope = method, 0.25, 1e-3, "ALL"
    left_out = [op for op in job.operations if op.enabled and kinds is not None and op.kind not in kinds]
    for op in left_out:
        op.enabled = False
    start = time.perf_counter()
    try:
        result = bpy.ops.intaglio.simulate()
    finally:
        for op in left_out:
            op.enabled = True
    if result != {"FINISHED"}:
        sys.exit(f"demo: Simulate ({method}) failed ({result})")
    stock = bpy.data.objects["Stock (simulated)"]
    stock.hide_render = True  # the render shows the toolpaths
    mesh = stock.data
    kinds_done = sorted({op.kind for op in job.operations if op.enabled and op not in left_out})
    print(f"demo: simulation {method} of {','.join(kinds_done)} took {time.perf_counter() - start:.1f} s: "
          f"{len(mesh.vertices)} vertices, {len(mesh.polygons)} faces")
    if stock_out is not None:
        stock_out.mkdir(parents=True, exist_ok=True)
        arrays = {"vertices": np.empty(3 * len(mesh.vertices), dtype=np.float64),
                  "loop_start": np.empty(len(mesh.polygons), dtype=np.int32),
                  "loop_total": np.empty(len(mesh.polygons), dtype=np.int32),
                  "loop_vertex": np.empty(len(mesh.loops), dtype=np.int32)}
        mesh.vertices.foreach_get("co", arrays["vertices"])
        mesh.polygons.foreach_get("loop_start", arrays["loop_start"])
        mesh.polygons.foreach_get("loop_total", arrays["loop_total"])
        mesh.loops.foreach_get("vertex_index", arrays["loop_vertex"])
        arrays["vertices"] = arrays["vertices"].reshape(-1, 3)  # 1 Blender unit = 1 mm in the demo scene
        np.savez(stock_out / f"stock-{method.lower()}.npz", **arrays)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--zip", required=True, type=Path, help="the extension zip from `make dist`")
    parser.add_argument("--out", default=Path("out"), type=Path, help="folder for demo.blend/.ngc/.png")
    parser.add_argument("--simulate", default="fast", help="simulation methods to run in turn, comma-separated: "
                        "fast, exact (default: fast; 'none' for no simulation)")
    parser.add_argument("--stock-out", type=Path, help="folder to save each simulated stock mesh in, as "
                        "stock-<method>.npz (vertices, faces as loop_start/loop_total/loop_vertex)")
    parser.add_argument("--exact-kinds", help="operation kinds the Exact simulation covers, comma-separated, e.g. "
                        "POCKET,PROFILE,VCARVE (default: all; its booleans take ~0.1 s a move, and the relief "
                        "finishes have ~100,000 moves)")
    args = parser.parse_args(argv)
    methods = [m.strip().upper() for m in args.simulate.split(",") if m.strip().lower() != "none"]
    if not set(methods) <= {"FAST", "EXACT"}:
        parser.error(f"--simulate takes fast and/or exact, not {args.simulate!r}")
    args.out.mkdir(parents=True, exist_ok=True)

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from batch_job import install_extension

    bpy, user = install_extension(args.zip)  # a fresh Blender user folder: the engine comes from the zip
    bpy.ops.wm.read_homefile(use_empty=True)
    import intaglio_native

    if not Path(intaglio_native.__file__).resolve().is_relative_to(Path(user).resolve()):
        sys.exit(f"demo: the engine was loaded from {intaglio_native.__file__}, not from the zip's wheel")
    print(f"demo: engine {intaglio_native.__version__} from the bundled wheel ({intaglio_native.__file__})")

    relief, lettering, plaque = build_scene(bpy)
    planned = setup_job(bpy, relief, lettering, plaque)
    if planned:
        result = bpy.ops.intaglio.compute_all()
        if result != {"FINISHED"}:
            sys.exit(f"demo: Compute All failed ({result})")
    exact_kinds = {k.strip().upper() for k in args.exact_kinds.split(",")} if args.exact_kinds else None
    for method in (methods if planned else []):  # the stock as the toolpaths leave it, coloured by deviation
        simulate(bpy, method, args.stock_out, exact_kinds if method == "EXACT" else None)
    ngc = args.out / "demo.ngc"
    if hasattr(bpy.ops.intaglio, "export_gcode") and planned:
        bpy.context.scene.intaglio.post = "linuxcnc"
        result = bpy.ops.intaglio.export_gcode(filepath=str(ngc.resolve()))
        if result != {"FINISHED"}:
            sys.exit(f"demo: G-code export failed ({result})")
    else:
        print("demo: no G-code written: " + ("no operation kind is available yet" if not planned
                                             else "the G-code export has not landed yet"))
    render(bpy, (args.out / "demo.png").resolve())
    blend = (args.out / "demo.blend").resolve()
    blend.unlink(missing_ok=True)  # no demo.blend1 backup of an earlier run
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    for name in ("intaglio_native", "manifold3d", "shapely"):  # where the bundled wheels were imported from
        if name in sys.modules:
            print(f"demo: module {name} {getattr(sys.modules[name], '__version__', '?')} "
                  f"from {sys.modules[name].__file__}")
    print(f"demo: operations {planned}; wrote {', '.join(sorted(p.name for p in args.out.iterdir()))}")


if __name__ == "__main__":
    main()
