"""What the test modules share (no test module imports another; conftest.py holds the fixtures):

    meshes      small named shapes built in code (cube, icosahedron, grid, flat_grid, ...), DEGENERATE
    compare     assert_same_mesh: two meshes bit for bit
    tables      random_table: random CSR tables
    gpu         hand-built plans, GPU frames against the numpy reference, run_pipeline, real plans
                of the OpenSubdiv regression shapes, the limit-normals kernel run alone
    edits       sharpness edits (set_edges, set_vertices) and check_incremental_edits on the GPU
    render      reference images: check_reference, compare_images, non_background
    stages      USD stages built in code (write_z_up_stage)
    osd_golden  the OpenSubdiv golden data of tests/data/osd-golden*/
    threejs     three.js in headless Chromium: validate_gltf, render_in_three
    viewer      the viewer tests' window, clock and events
"""
