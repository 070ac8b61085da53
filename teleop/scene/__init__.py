"""The 3D scene every trace carries (docs/traces.md, "Scene"): `static` (the phantom, the
tissue, constraints and fixtures, the base and tool frames), `moving` (the time-varying
entities and the writer's columns for them), `robot` (the URDF and its joints), `session` (what
a session declares), `encode` (static archetypes as arrow) and `decimate` (big meshes capped)."""
