"""The viewer.  This build has the headless preview that `semisharp view` runs (preview.py); the
interactive glfw window with its ImGui panel is still to come."""
