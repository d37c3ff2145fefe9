"""The viewer: `semisharp view` opens a glfw window with an ImGui panel (window.py: run_viewer).

Layers: window.py (glfw events, the frame loop) -> input.py (events as actions) and panel.py
(ImGui) -> state.py (the document: mesh, options, camera; plans built on worker.py's thread; no
GL, no ImGui) <- scene.py (the GPU objects derived from the state, and the drawing)."""
