"""A headless batch job: relief finish of a model plus a V-carve of a text.

Copy and adapt it. It runs two ways:

  With the bpy module from PyPI (the extension zip is installed into a
  temporary Blender user folder first):
      python examples/batch_job.py --zip dist/intaglio-0.1.0.zip --stl relief.stl \
          --text "Hello" --out out/job.ngc

  With Blender itself, where the extension is already installed:
      blender -b model.blend -P examples/batch_job.py -- --relief-object Relief --out job.ngc

Steps: open a .blend or import an STL; set up the job (tools, optionally a
3D roughing of the model (--rough DIAMETER), a raster finish of it, a V-carve
of the text); compute; simulate the stock;
write G-code (and the .blend beside it). Every step goes through the
add-on's operators, exactly as the buttons in the sidebar do.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

def addon_module() -> str:
    """The enabled Intaglio add-on's module name (bl_ext.<repository>.intaglio)."""
    import bpy

    for name in bpy.context.preferences.addons.keys():
        if name.startswith("bl_ext.") and name.endswith(".intaglio"):
            return name
    sys.exit("the Intaglio extension is not enabled")


def install_extension(zip_path: Path):
    """Install the zip into a fresh Blender user folder; returns bpy. Call before anything imports bpy."""
    user = tempfile.mkdtemp(prefix="intaglio-batch-user-")
    os.environ["BLENDER_USER_RESOURCES"] = user
    import bpy

    result = bpy.ops.extensions.package_install_files(filepath=str(zip_path.resolve()), repo="user_default",
                                                      enable_on_install=True)
    if result != {"FINISHED"} or not hasattr(bpy.types.Scene, "intaglio"):
        sys.exit(f"installing {zip_path} failed ({result})")
    return bpy, user


def check(result, what: str) -> None:
    if result != {"FINISHED"}:
        sys.exit(f"{what} failed ({result})")


def add_tool(bpy, kind: str, name: str, number: int, diameter: float, **extra):
    check(bpy.ops.intaglio.tool_add(kind=kind), f"adding tool {name}")
    tool = bpy.context.scene.intaglio.tools[-1]
    tool.name, tool.number, tool.diameter = name, number, diameter
    for key, value in extra.items():
        setattr(tool, key, value)
    return tool


def add_operation(bpy, kind: str, sources, tool_name: str, **params):
    """An operation of `kind` on `sources` (objects) with the named tool; returns it, or None if unavailable."""
    from importlib import import_module

    operations = import_module(f"{addon_module()}.cam.operations")
    reason = operations.unavailable_reason(kind)
    if reason:
        print(f"skipping {operations.KINDS[kind].label}: {reason}")
        return None
    bpy.ops.object.select_all(action="DESELECT")
    for obj in sources:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = sources[0]
    check(bpy.ops.intaglio.operation_add(kind=kind), f"adding a {kind} operation")
    op = bpy.context.scene.intaglio.operations[-1]
    op.tool_name = tool_name
    for key, value in params.items():
        setattr(op, key, value)
    return op


def main(argv=None):
    if "--" in sys.argv:  # blender -b ... -P batch_job.py -- <our arguments>
        argv = sys.argv[sys.argv.index("--") + 1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--zip", type=Path, help="extension zip to install first (bpy module use)")
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--blend", type=Path, help=".blend file to open")
    src.add_argument("--stl", type=Path, help="STL model to import (in mm)")
    parser.add_argument("--relief-object", help="name of the mesh to finish (default: all meshes)")
    parser.add_argument("--text", default="", help="text to V-carve beside the model")
    parser.add_argument("--stepover", type=float, default=0.5, help="raster stepover (mm)")
    parser.add_argument("--rough", type=float, default=0.0, metavar="DIAMETER",
                        help="rough the model first with a flat end mill of this diameter (mm; 0: no roughing)")
    parser.add_argument("--post", default="linuxcnc", help="G-code post: linuxcnc, grbl or mach3")
    parser.add_argument("--simulate", choices=["FAST", "EXACT", "NONE"], default="FAST")
    parser.add_argument("--out", type=Path, required=True, help="G-code file to write")
    args = parser.parse_args(argv)

    if args.zip:
        bpy, _ = install_extension(args.zip)
    else:
        import bpy
        if not hasattr(bpy.types.Scene, "intaglio"):
            sys.exit("the Intaglio extension is not enabled in this Blender: pass --zip or install it first")
    if args.blend:
        bpy.ops.wm.open_mainfile(filepath=str(args.blend.resolve()))
    elif args.stl:
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.context.scene.unit_settings.scale_length = 0.001  # STL units are mm: 1 BU = 1 mm
        check(bpy.ops.wm.stl_import(filepath=str(args.stl.resolve())), f"importing {args.stl}")
    scene = bpy.context.scene
    meshes = [o for o in scene.objects if o.type == "MESH"]
    if args.relief_object:
        meshes = [o for o in meshes if o.name == args.relief_object]
    if not meshes:
        sys.exit("no mesh to machine: open a .blend with a mesh, import an STL, or fix --relief-object")

    if args.rough > 0:  # 3D roughing: levels 2 mm apart, loops 40% of the tool apart, 0.5 mm left for the finish
        add_tool(bpy, "FLAT", f"Flat {args.rough:g} mm", 3, args.rough)
        add_operation(bpy, "ROUGHING", meshes, f"Flat {args.rough:g} mm", rough_stepdown=2.0,
                      rough_stepover=0.4 * args.rough, rough_stock_to_leave=0.5, sampling=0.5)
    add_tool(bpy, "BALL", "Ball 3 mm", 1, 3.0)
    add_operation(bpy, "RASTER", meshes, "Ball 3 mm", stepover=args.stepover, sampling=0.25)
    if args.text:
        add_tool(bpy, "V", "V-bit 60", 2, 12.0, angle=60.0)
        lo = min(min((o.matrix_world @ __import__("mathutils").Vector(c)).y for c in o.bound_box) for o in meshes)
        bpy.ops.object.text_add(location=(meshes[0].location.x, lo - 20.0 / (1000 * scene.unit_settings.scale_length),
                                          meshes[0].location.z))
        text = bpy.context.active_object
        text.data.body = args.text
        text.data.size = 12.0 / (1000 * scene.unit_settings.scale_length)  # 12 mm letters
        add_operation(bpy, "VCARVE", [text], "V-bit 60", max_depth=4.0)
    job = scene.intaglio
    if not job.operations:
        sys.exit("no operation could be set up (see the messages above)")
    check(bpy.ops.intaglio.compute_all(), "computing the toolpaths")
    if args.simulate != "NONE":
        job.sim_method = args.simulate
        check(bpy.ops.intaglio.simulate(), "simulating the stock")
    job.post = args.post
    args.out.parent.mkdir(parents=True, exist_ok=True)
    check(bpy.ops.intaglio.export_gcode(filepath=str(args.out.resolve())), "writing G-code")
    blend = args.out.with_suffix(".blend")
    bpy.ops.wm.save_as_mainfile(filepath=str(blend.resolve()))
    print(f"wrote {args.out} and {blend}")


if __name__ == "__main__":
    main()
