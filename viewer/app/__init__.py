"""The viewer: `semisharp view` opens a glfw window with an ImGui panel (window.py: run_viewer).

Layers: window.py (glfw events, the frame loop) -> input.py (events as actions) and panel.py
(ImGui) -> state.py (a thin facade: options, camera, view; no GL, no ImGui) over three rooms,
document.py (mesh, selection, sharpness, holes, moves, undo), files.py (open, save, journal,
recovery, prompts) and plans.py (keys, cache, worker.py's thread, what is shown, latency), all on
one clock (clock.py) <- scene.py (the GPU objects derived from the state, and the drawing)."""
