"""bpy <-> numpy adapters: the only place that converts scene units to mm."""
