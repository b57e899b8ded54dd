"""Intaglio's CAM layer: operations, toolpaths, ordering, linking and posts.

Nothing here imports bpy: it works on numpy arrays in millimetres and calls
the compiled engine (intaglio_native). Batch scripts may use it directly.
"""
