"""semisharp: semi-sharp subdivision shading (Catmull-Clark with creases, subdivided and blended normals)."""

__version__ = "0.1.0"
