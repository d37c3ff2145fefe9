// semisharp: the heat map (viewer/colormap.py), included by the shaders that draw it.
//
// HEAT_STOPS (a vec3 array constructor of HEAT_STOP_COUNT colours, equally spaced on [0, 1]) is
// defined by the host from viewer.colormap.HEAT_STOPS, the stops Python's colour bars use too.
#ifndef HEAT_STOPS
#error "colormap.glsl: HEAT_STOPS is not defined; load shaders through viewer/gpu/programs.py"
#endif

// blue (0) -> cyan -> green -> yellow -> red (1), linear between the stops; x clamped to [0, 1]
vec3 heat(float x)
{
    x = clamp(x, 0.0, 1.0);
    const vec3 stops[HEAT_STOP_COUNT] = HEAT_STOPS;
    float t = x * float(HEAT_STOP_COUNT - 1);
    int i = min(int(t), HEAT_STOP_COUNT - 2);
    return mix(stops[i], stops[i + 1], t - float(i));
}
