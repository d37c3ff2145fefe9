#!/usr/bin/env python3
"""The pictures of docs/viewer.md that show the panel's overlays and its file browser, taken from
the real viewer window:

    xvfb-run -s "-screen 0 1920x1080x24" python3 tools/viewer_screenshots.py

docs/viewer.png (the README's picture): the bundled icosahedron in the weights mode, split into
variant A (left) and B (right) as `V` splits it, at Figure 4's settings (level 4, weights from level 3); docs/viewer-labels.png: the same model in the weights mode, its label in the top left
corner of the view and the colour bar at the bottom right (what
``semisharp view assets/icosahedron_creases.obj --mode weights --frames 3 --screenshot OUT.png
--size 1280x800`` shows); docs/viewer-browser.png: the file browser, opened with a click on
Browse..., in the folder of the bundled models; docs/viewer-scene.png: a USD scene (needs usd-core)
composed of the bundled models by reference, side by side, with the outliner, one of them selected
and its cage shown.  The clicks go through the window's event handlers as in
tests/test_viewer_panel.py.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SIZE = (1280, 800)


def click(viewer, rect) -> None:
    import glfw
    at = ((rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2)
    glfw.set_cursor_pos(viewer.window, *at)       # ImGui's glfw backend reads the pointer
    viewer.mouse_move(*at)
    viewer.step()
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
    viewer.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
    for _ in range(4):
        viewer.step()


def main() -> int:
    from viewer.app.recent import RecentFiles
    from viewer.app.window import ViewerWindow
    from viewer.gpu.png import write_png
    from viewer.options import Options
    from viewer.resources import asset_path

    model = asset_path("icosahedron_creases.obj")
    with ViewerWindow(str(model), Options(mode="weights"), size=SIZE, recent=RecentFiles(None)) as viewer:
        viewer.wait_until_shown()
        for _ in range(4):
            viewer.step()
        write_png(ROOT / "docs" / "viewer-labels.png", viewer.pixels())
        viewer.panel.browser.last_folder = Path(model).parent     # (a bundled model's starts in the cwd)
        click(viewer, viewer.panel.item_rects["browse"])
        browser = viewer.panel.browser
        click(viewer, browser.rects["entry:suzanne_creases.obj"])
        write_png(ROOT / "docs" / "viewer-browser.png", viewer.pixels())
        click(viewer, browser.rects["cancel"])                    # close the browser
        viewer.state.set_both(level=4, weights_level=3)          # Figure 4's settings
        viewer.wait_until_shown()
        viewer.state.apply_preset("variants")
        viewer.wait_until_shown()
        for _ in range(6):
            viewer.step()
        write_png(ROOT / "docs" / "viewer.png", viewer.pixels())
    print("wrote docs/viewer-labels.png, docs/viewer-browser.png, docs/viewer.png")
    scene_picture()
    return 0


def scene_picture() -> None:
    """docs/viewer-scene.png: the bundled models referenced into one stage, in the viewer."""
    import tempfile

    try:
        from pxr import Gf, Usd, UsdGeom
    except ImportError:
        print("docs/viewer-scene.png left as it is: usd-core is not installed")
        return
    from viewer.app.recent import RecentFiles
    from viewer.app.window import ViewerWindow
    from viewer.gpu.png import write_png
    from viewer.mesh.io import read_mesh, write_mesh
    from viewer.options import Options
    from viewer.resources import asset_path

    names = ("cube_creases", "icosahedron_creases", "suzanne_creases", "tripod_creases")
    with tempfile.TemporaryDirectory() as folder:
        stage = Usd.Stage.CreateNew(str(Path(folder) / "shelf.usda"))
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
        UsdGeom.Xform.Define(stage, "/Shelf")
        x = 0.0
        for name in names:
            mesh = read_mesh(asset_path(f"{name}.obj"))
            write_mesh(mesh, Path(folder) / f"{name}.usda")
            lo, hi = mesh.positions.min(0), mesh.positions.max(0)
            scale = 2.0 / float((hi - lo).max())
            prim = stage.DefinePrim(f"/Shelf/{name.split('_')[0].capitalize()}")   # typed by what it references
            prim.GetReferences().AddReference(f"./{name}.usda")
            api = UsdGeom.XformCommonAPI(UsdGeom.Xformable(prim))
            api.SetScale(Gf.Vec3f(scale, scale, scale))
            api.SetTranslate(Gf.Vec3d(x - scale * float(lo[0]), -scale * float(lo[1]), 0.0))
            x += scale * float(hi[0] - lo[0]) + 0.6
        stage.GetRootLayer().Save()
        with ViewerWindow(str(Path(folder) / "shelf.usda"), Options(level=3), size=SIZE, recent=RecentFiles(None),
                          cage=True) as viewer:
            viewer.wait_until_shown()
            viewer.state.select_mesh(2)
            for _ in range(6):
                viewer.step()
            write_png(ROOT / "docs" / "viewer-scene.png", viewer.pixels())
    print("wrote docs/viewer-scene.png")


if __name__ == "__main__":
    sys.exit(main())
