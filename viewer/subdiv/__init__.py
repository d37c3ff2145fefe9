"""Subdivision: control mesh -> levels and their vertex tables, cut along OpenSubdiv's layers.

    rules.py              Sdc: the rules as pure functions of valence and sharpness (both schemes)
    masks.py              Sdc on a level: sharpness decay and every edge/vertex point's mask weights
    topology.py           Vtr: a level's topology as flat arrays (Level), its derived arrays, the
                          Refinement record a step hands its child
    quad_children.py      Vtr: Catmull-Clark's child quads in closed form (QuadRefinement)
    triangle_children.py  Vtr: Loop's child triangles in closed form (TriangleRefinement)
    assembly.py           Far: masks on topology as the rows of the vertex table
    tables.py             Far: the table records (CSR) and their numpy apply
    refine.py, loop.py    the entry points: control level and one step, Catmull-Clark and Loop
    hierarchy.py          every level of a uniform refinement; the schemes side by side
    sectors.py, limit.py, loop_limit.py, patched.py, cage.py   sectors, limit stencils, patched
                          tables, the control cage
"""
