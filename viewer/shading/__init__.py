"""Shading: a Plan (every table one picture needs, position-free) from a control mesh and options.

    slots.py, normals.py        the normal slots of every level and the normal tables between them
    limit_normals.py            the limit normals N_L (tangent tables per slot)
    blend_weights.py            the blend weights b at level W (methods: viewer.weight_methods)
    plan.py, table_fields.py    the Plan record; the one description of its tables (TABLES)
    build.py                    build_plan and PlanBuilder (topology kept across edits)
    local.py, incremental.py    a sharpness edit rebuilt near the edit (PlanDeltas); what an edit reaches
    upload.py                   PlanUpload: what the GPU needs of a plan beyond its tables, made off
                                the window's thread
    evaluate.py, quality.py     the numpy reference evaluator; the measures
"""
