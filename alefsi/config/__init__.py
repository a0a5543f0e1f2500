"""The inputs of a run: the physical case (scaled units), the numerics (one validated table), the
presets, and the checks made before any mesh is built.  No dolfin."""
