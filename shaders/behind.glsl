// Visibility of cage elements as picking judges it (viewer/app/picking.py): an element counts as
// visible where it lies behind the drawn surface by at most `slack` (a fraction of its own size,
// in view units).  Its fragments therefore write the depth of the point `slack` nearer the eye on
// the view axis (the screen position stays the element's), and the depth test against the
// surface's depth buffer (LEQUAL: visible, GREATER: hidden) decides exactly that.
// The including shader declares `uniform mat4 projection`.

float slackened_depth(float view_depth, float slack)
{
    float z = -max(view_depth - slack, 1e-6 * view_depth);   // view-space z, in front of the eye
    vec4 clip = projection * vec4(0.0, 0.0, z, 1.0);
    float ndc = clip.z / clip.w;
    return clamp(gl_DepthRange.near + gl_DepthRange.diff * (0.5 * ndc + 0.5), 0.0, 1.0);
}
