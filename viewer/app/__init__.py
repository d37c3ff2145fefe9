"""The interactive viewer: glfw window, Dear ImGui panel, camera, picking and edits."""
