// osd_timing.cpp -- dev-time tool of the semisharp project: OpenSubdiv's side of `semisharp bench
// --against-opensubdiv`.
//
// Reads one OBJ shape (the dialect of osd_reference: v, f, t crease / corner / hole /
// interpolateboundary / smoothtriangles), and times, for uniform refinement to LEVEL:
//
//   build   Far::TopologyRefinerFactory<TopologyDescriptor>::Create + RefineUniform(LEVEL)
//           + Far::StencilTableFactory::Create (vertex stencils of the last level from the
//           control vertices: generateIntermediateLevels = false, factorized; --intermediate
//           keeps every level's stencils instead)
//   eval    Osd::CpuEvaluator::EvalStencils on float xyz positions (one thread), every stencil
//   gl_eval Osd::GLComputeEvaluator::EvalStencils (libosdGPU) over an Osd::GLStencilTableSSBO of
//           the same table, float xyz positions in Osd::GLVertexBuffers, in a headless EGL
//           OpenGL 4.3+ core context (no surface); glFinish before and after each run.  Where no
//           such context can be made (or the tool was built without libosdGPU / EGL), gl_eval_ms
//           is null and gl_note says why; the other timings are unaffected.
//
// --full-topology: RefineUniform with fullTopologyInLastLevel = true (the last level's edges and
// their relations too, which a user who draws or edits the refined mesh needs; our tables build
// them as well).  Without it the last level holds only what interpolation needs.
//
// Each is run once to warm up and then REPEAT times (fewer when one run takes longer than the
// budget of about 3 s); it prints one JSON object: medians and min / max in milliseconds, the
// refined vertex count, the stencil count and entries.
//
// Usage:  osd_timing SHAPE.obj LEVEL [uniform|chaikin] [--repeat N] [--intermediate] [--loop]
//                    [--full-topology] [--no-gl]
// (--loop: Loop's scheme, for a mesh of triangles; else Catmull-Clark; --no-gl: gl_eval left out)
//
// Not part of the product: nothing in viewer/ links it; bench builds it with build.sh when
// libosd-dev and g++ are present.

#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/far/stencilTable.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/osd/bufferDescriptor.h>
#include <opensubdiv/osd/cpuEvaluator.h>
#include <opensubdiv/version.h>

#ifndef OSD_TIMING_NO_GL
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <opensubdiv/osd/opengl.h>
#include <opensubdiv/osd/glComputeEvaluator.h>
#include <opensubdiv/osd/glVertexBuffer.h>

// libosdGPU calls OpenGL through function pointers of its own loader, which it fills (from the
// libGL.so.1 it opens: glvnd's entry points, which dispatch to the EGL context made current)
// only when the application asks; the loader's header is not installed, its entry point is
// exported by libosdGPU.
namespace OpenSubdiv { namespace internal { namespace GLLoader {
bool applicationInitializeGL();
} } }
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace OpenSubdiv;

namespace {

[[noreturn]] void die(std::string const & msg) {
    std::cerr << "osd_timing: error: " << msg << "\n";
    std::exit(2);
}

struct Input {
    std::vector<float> verts;
    std::vector<int> faceSizes, faceVerts;
    std::vector<int> creasePairs;
    std::vector<float> creaseWeights;
    std::vector<int> cornerVerts;
    std::vector<float> cornerWeights;
    std::vector<int> holes;
    Sdc::Options::VtxBoundaryInterpolation boundary = Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
    Sdc::Options::TriangleSubdivision triangles = Sdc::Options::TRI_SUB_CATMARK;
};

Input readObj(std::string const & path) {
    std::ifstream in(path);
    if (!in) die("cannot open " + path);
    Input s;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string kw;
        if (!(ls >> kw)) continue;
        if (kw == "v") {
            float x = 0, y = 0, z = 0;
            ls >> x >> y >> z;
            s.verts.insert(s.verts.end(), {x, y, z});
        } else if (kw == "f") {
            std::string tok;
            int n = 0, nv = (int)(s.verts.size() / 3);
            while (ls >> tok) {
                int idx = std::atoi(tok.substr(0, tok.find('/')).c_str());
                s.faceVerts.push_back(idx > 0 ? idx - 1 : idx + nv);
                ++n;
            }
            s.faceSizes.push_back(n);
        } else if (kw == "t") {
            std::string name, counts;
            ls >> name >> counts;
            int ni = 0, nf = 0, ns = 0;
            if (std::sscanf(counts.c_str(), "%d/%d/%d", &ni, &nf, &ns) != 3) die("bad t line");
            std::vector<int> ints(ni);
            std::vector<float> floats(nf);
            std::vector<std::string> strings(ns);
            for (auto & v : ints) ls >> v;
            for (auto & v : floats) ls >> v;
            for (auto & v : strings) ls >> v;
            if (name == "crease" && ni >= 2 && nf >= 1) {
                size_t pairs = ints.size() / 2;
                for (size_t k = 0; k < pairs; ++k) {
                    s.creasePairs.insert(s.creasePairs.end(), {ints[2 * k], ints[2 * k + 1]});
                    s.creaseWeights.push_back(std::max(0.0f, floats.size() >= pairs ? floats[k] : floats[0]));
                }
            } else if (name == "corner" && ni >= 1 && nf >= 1) {
                for (size_t k = 0; k < ints.size(); ++k) {
                    s.cornerVerts.push_back(ints[k]);
                    s.cornerWeights.push_back(std::max(0.0f, floats.size() >= ints.size() ? floats[k] : floats[0]));
                }
            } else if (name == "hole") {
                s.holes.insert(s.holes.end(), ints.begin(), ints.end());
            } else if (name == "interpolateboundary" && ni >= 1) {
                s.boundary = ints[0] == 0 ? Sdc::Options::VTX_BOUNDARY_NONE
                           : ints[0] == 2 ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                                          : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
            } else if (name == "smoothtriangles" && ns >= 1 && strings[0] == "smooth") {
                s.triangles = Sdc::Options::TRI_SUB_SMOOTH;
            }
        }
    }
    return s;
}

double now_ms() {
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

struct Stats { double median, min, max; int runs; };

template <class F>
Stats timeIt(F && fn, int repeat, double budget_ms) {
    fn();  // warm-up
    std::vector<double> t;
    double start = now_ms();
    for (int i = 0; i < repeat; ++i) {
        double t0 = now_ms();
        fn();
        t.push_back(now_ms() - t0);
        if (now_ms() - start > budget_ms && t.size() >= 1) break;
    }
    std::sort(t.begin(), t.end());
    size_t n = t.size();
    double med = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
    return {med, t.front(), t.back(), (int)n};
}

void putStats(char const * name, Stats const & s) {
    std::printf("\"%s_ms\": %.4f, \"%s_min_ms\": %.4f, \"%s_max_ms\": %.4f, \"%s_runs\": %d, ",
                name, s.median, name, s.min, name, s.max, name, s.runs);
}

#ifndef OSD_TIMING_NO_GL
// A headless OpenGL 4.3+ core context through EGL: Mesa's surfaceless platform where it is
// offered, else the default display; no surface (EGL_KHR_surfaceless_context).  Empty string on
// success, else what failed.
std::string makeHeadlessContext() {
    EGLDisplay dpy = EGL_NO_DISPLAY;
    char const * clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay = (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (clientExt && std::strstr(clientExt, "EGL_MESA_platform_surfaceless") && getPlatformDisplay)
        dpy = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor)) {
        dpy = eglGetDisplay(EGL_DEFAULT_DISPLAY);
        if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor))
            return "no EGL display could be initialized";
    }
    char const * ext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!ext || !std::strstr(ext, "EGL_KHR_surfaceless_context"))
        return "EGL display without EGL_KHR_surfaceless_context";
    if (!eglBindAPI(EGL_OPENGL_API)) return "eglBindAPI(EGL_OPENGL_API) failed";
    EGLint cfgAttrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg = nullptr;
    EGLint ncfg = 0;
    bool noConfig = std::strstr(ext, "EGL_KHR_no_config_context") != nullptr;
    if (!eglChooseConfig(dpy, cfgAttrs, &cfg, 1, &ncfg) || ncfg < 1) {
        if (!noConfig) return "no EGL config for desktop OpenGL";
        cfg = nullptr;   // EGL_NO_CONFIG_KHR
    }
    EGLint ctxAttrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                         EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctxAttrs);
    if (ctx == EGL_NO_CONTEXT) return "no OpenGL 4.3 core context (eglCreateContext failed)";
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) return "eglMakeCurrent failed";
    return "";
}

#endif

std::string jsonString(std::string const & s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if ((unsigned char)c < 0x20) { out += ' '; continue; }
        out += c;
    }
    return out + "\"";
}
} // namespace

int main(int argc, char ** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    int repeat = 7;
    bool intermediate = false, loop = false, fullTopology = false, useGl = true, glOnly = false;
    std::vector<std::string> pos;
    for (size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--repeat" && i + 1 < args.size()) repeat = std::max(1, std::atoi(args[++i].c_str()));
        else if (args[i] == "--intermediate") intermediate = true;
        else if (args[i] == "--loop") loop = true;
        else if (args[i] == "--full-topology") fullTopology = true;
        else if (args[i] == "--no-gl") useGl = false;
        else if (args[i] == "--gl-only") glOnly = true;   // one build and one CPU evaluation: the GL evaluation's timing
        else pos.push_back(args[i]);
    }
    if (pos.size() < 2 || pos.size() > 3) {
        std::cerr << "usage: osd_timing SHAPE.obj LEVEL [uniform|chaikin] [--repeat N] [--intermediate] [--loop] "
                     "[--full-topology] [--no-gl] [--gl-only]\n";
        return 1;
    }
    Input in = readObj(pos[0]);
    int level = std::atoi(pos[1].c_str());
    if (level < 1 || level > 10) die("LEVEL must be 1..10");
    bool chaikin = pos.size() == 3 && pos[2] == "chaikin";

    Sdc::Options opts;
    opts.SetVtxBoundaryInterpolation(in.boundary);
    opts.SetCreasingMethod(chaikin ? Sdc::Options::CREASE_CHAIKIN : Sdc::Options::CREASE_UNIFORM);
    opts.SetTriangleSubdivision(in.triangles);

    Far::TopologyDescriptor desc;
    desc.numVertices = (int)(in.verts.size() / 3);
    desc.numFaces = (int)in.faceSizes.size();
    desc.numVertsPerFace = in.faceSizes.data();
    desc.vertIndicesPerFace = in.faceVerts.data();
    desc.numCreases = (int)in.creaseWeights.size();
    desc.creaseVertexIndexPairs = in.creasePairs.empty() ? nullptr : in.creasePairs.data();
    desc.creaseWeights = in.creaseWeights.empty() ? nullptr : in.creaseWeights.data();
    desc.numCorners = (int)in.cornerWeights.size();
    desc.cornerVertexIndices = in.cornerVerts.empty() ? nullptr : in.cornerVerts.data();
    desc.cornerWeights = in.cornerWeights.empty() ? nullptr : in.cornerWeights.data();
    desc.numHoles = (int)in.holes.size();
    desc.holeIndices = in.holes.empty() ? nullptr : in.holes.data();

    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    Far::StencilTableFactory::Options so;
    so.generateIntermediateLevels = intermediate;
    so.factorizeIntermediateLevels = true;
    so.generateOffsets = true;
    so.interpolationMode = Far::StencilTableFactory::INTERPOLATE_VERTEX;

    std::unique_ptr<Far::StencilTable const> table;
    int vertices = 0;
    double refine_last = 0, stencil_last = 0;
    std::vector<double> refine_t, stencil_t;
    auto build = [&]() {
        double t0 = now_ms();
        std::unique_ptr<Far::TopologyRefiner> refiner(Factory::Create(desc, Factory::Options(loop ? Sdc::SCHEME_LOOP : Sdc::SCHEME_CATMARK, opts)));
        if (!refiner) die("OpenSubdiv refused the shape " + pos[0]);
        Far::TopologyRefiner::UniformOptions uo(level);
        uo.fullTopologyInLastLevel = fullTopology;
        refiner->RefineUniform(uo);
        double t1 = now_ms();
        table.reset(Far::StencilTableFactory::Create(*refiner, so));
        double t2 = now_ms();
        vertices = refiner->GetLevel(level).GetNumVertices();
        refine_last = t1 - t0;
        stencil_last = t2 - t1;
        refine_t.push_back(refine_last);
        stencil_t.push_back(stencil_last);
    };
    Stats b = timeIt(build, glOnly ? 1 : repeat, 3000.0);

    int n0 = desc.numVertices;
    int rows = table->GetNumStencils();
    std::vector<float> src(in.verts.begin(), in.verts.end()), dst(3 * (size_t)rows);
    Osd::BufferDescriptor desc3(0, 3, 3);
    auto eval = [&]() {
        Osd::CpuEvaluator::EvalStencils(src.data(), desc3, dst.data(), desc3,
                                        &table->GetSizes()[0], &table->GetOffsets()[0],
                                        &table->GetControlIndices()[0], &table->GetWeights()[0], 0, rows);
    };
    Stats e = timeIt(eval, glOnly ? 1 : std::max(repeat, 15), 2000.0);
    double checksum = 0;
    for (float x : dst) checksum += x;

    // OpenSubdiv's GL compute evaluator over the same table, on the same driver as ours
    std::string glNote, glRenderer;
    Stats g{0, 0, 0, 0};
    double glChecksum = 0;
    bool glOk = false;
#ifdef OSD_TIMING_NO_GL
    glNote = useGl ? "osd_timing was built without libosdGPU / EGL" : "--no-gl";
#else
    if (!useGl) {
        glNote = "--no-gl";
    } else if ((glNote = makeHeadlessContext()).empty()) {
        char const * r = (char const *)glGetString(GL_RENDERER);
        glRenderer = r ? r : "?";
        bool loaded = OpenSubdiv::internal::GLLoader::applicationInitializeGL();
        std::unique_ptr<Osd::GLStencilTableSSBO> ssbo;
        std::unique_ptr<Osd::GLVertexBuffer> srcBuf, dstBuf;
        std::unique_ptr<Osd::GLComputeEvaluator> ev;
        if (loaded) {
            ssbo.reset(Osd::GLStencilTableSSBO::Create(table.get()));
            srcBuf.reset(Osd::GLVertexBuffer::Create(3, n0));
            dstBuf.reset(Osd::GLVertexBuffer::Create(3, rows));
            ev.reset(Osd::GLComputeEvaluator::Create(desc3, desc3, Osd::BufferDescriptor(), Osd::BufferDescriptor()));
        }
        if (!loaded) {
            glNote = "OpenSubdiv's GL loader found no OpenGL functions";
        } else if (!ssbo || !srcBuf || !dstBuf || !ev) {
            glNote = "Osd::GLComputeEvaluator::Create failed (compute shader not compiled)";
        } else {
            srcBuf->UpdateData(src.data(), 0, n0);
            glFinish();
            bool okRun = true;
            auto glEval = [&]() {
                glFinish();
                okRun = Osd::GLComputeEvaluator::EvalStencils(srcBuf.get(), desc3, dstBuf.get(), desc3, ssbo.get(), ev.get()) && okRun;
                glFinish();
            };
            g = timeIt(glEval, std::max(repeat, 15), 2000.0);
            std::vector<float> back(3 * (size_t)rows);
            glBindBuffer(GL_ARRAY_BUFFER, dstBuf->BindVBO());
            glGetBufferSubData(GL_ARRAY_BUFFER, 0, (GLsizeiptr)(back.size() * sizeof(float)), back.data());
            glBindBuffer(GL_ARRAY_BUFFER, 0);
            for (float x : back) glChecksum += x;
            GLenum err = glGetError();
            if (!okRun) glNote = "EvalStencils returned false";
            else if (err != GL_NO_ERROR) glNote = "GL error " + std::to_string((int)err);
            else glOk = true;
        }
    }
#endif

    std::sort(refine_t.begin(), refine_t.end());
    std::sort(stencil_t.begin(), stencil_t.end());
    std::printf("{");
    putStats("build", b);
    putStats("eval", e);
    if (glOk) {
        putStats("gl_eval", g);
        std::printf("\"gl_checksum\": %.6g, \"gl_renderer\": %s, ", glChecksum, jsonString(glRenderer).c_str());
    } else {
        std::printf("\"gl_eval_ms\": null, \"gl_note\": %s, ", jsonString(glNote).c_str());
    }
    std::printf("\"full_topology\": %s, ", fullTopology ? "true" : "false");
    std::printf("\"refine_ms\": %.4f, \"stencil_factory_ms\": %.4f, ", refine_t[refine_t.size() / 2],
                stencil_t[stencil_t.size() / 2]);
    std::printf("\"control_vertices\": %d, \"vertices\": %d, \"stencils\": %d, \"entries\": %zu, "
                "\"intermediate_levels\": %s, \"scheme\": \"%s\", \"checksum\": %.6g, \"opensubdiv\": \"%d.%d.%d\"}\n",
                n0, vertices, rows, table->GetControlIndices().size(), intermediate ? "true" : "false",
                loop ? "loop" : "catmark", checksum, OPENSUBDIV_VERSION_MAJOR, OPENSUBDIV_VERSION_MINOR, OPENSUBDIV_VERSION_PATCH);
    return 0;
}
