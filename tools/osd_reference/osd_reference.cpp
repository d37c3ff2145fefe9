// osd_reference.cpp -- dev-time tool of the semisharp project.
//
// Reads one OBJ shape (OpenSubdiv regression-shape dialect with "t" tags), refines it
// uniformly with OpenSubdiv's Far library (Catmull-Clark) and writes the refined vertices
// (positions, limit positions, limit tangents, vertex tags, parents), faces and sharp edges
// of the last level to a plain text file.  The format is documented in
// tests/data/osd-golden/README.md, the tool in tools/osd_reference/README.md.
//
// Usage:  osd_reference SHAPE.obj LEVEL uniform|chaikin OUT.txt [NAME] [--scheme catmark|loop] [--pad K]
//
// --scheme loop refines with Sdc::SCHEME_LOOP instead of Sdc::SCHEME_CATMARK (every face must
// be a triangle); the output format is the same (there are no face-vertices: the from-faces
// block is empty).
// --pad K (testing only) forces the dummy-component padding described at padMesh() with
// a fan of K quads (triangles for Loop) even where it is not needed; the output must not change.
//
// Not part of the product: it only regenerates tests/data/osd-golden/ and tests/data/osd-golden-loop/.

#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/version.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace OpenSubdiv;

namespace {

// ---------------------------------------------------------------- primvar type

Sdc::SchemeType g_scheme = Sdc::SCHEME_CATMARK;

struct Point3 {
    double p[3];
    void Clear(void * = nullptr) { p[0] = p[1] = p[2] = 0.0; }
    void AddWithWeight(Point3 const & src, double w) {
        p[0] += w * src.p[0];
        p[1] += w * src.p[1];
        p[2] += w * src.p[2];
    }
};

// ---------------------------------------------------------------- OBJ reading

struct Tag {
    std::string name;
    std::vector<int> ints;
    std::vector<double> floats;
    std::vector<std::string> strings;
};

struct Shape {
    std::vector<double> verts;          // xyz
    std::vector<int> faceSizes;
    std::vector<int> faceVerts;         // 0-based
    std::vector<Tag> tags;
};

[[noreturn]] void die(std::string const & msg) {
    std::cerr << "osd_reference: error: " << msg << "\n";
    std::exit(2);
}

Shape readObj(std::string const & path) {
    std::ifstream in(path);
    if (!in) die("cannot open " + path);
    Shape s;
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        std::istringstream ls(line);
        std::string kw;
        if (!(ls >> kw)) continue;
        if (kw == "v") {
            double x = 0, y = 0, z = 0;
            if (!(ls >> x >> y >> z)) die("bad v line " + std::to_string(lineNo));
            s.verts.push_back(x); s.verts.push_back(y); s.verts.push_back(z);
        } else if (kw == "f") {
            std::string tok;
            int n = 0;
            int nv = (int)(s.verts.size() / 3);
            while (ls >> tok) {
                // only the first index of v/vt/vn counts
                std::string first = tok.substr(0, tok.find('/'));
                int idx = std::atoi(first.c_str());
                if (idx > 0) idx -= 1;            // 1-based
                else if (idx < 0) idx += nv;      // relative (OBJ negative index)
                else die("bad f index on line " + std::to_string(lineNo));
                s.faceVerts.push_back(idx);
                ++n;
            }
            if (n < 3) die("face with < 3 vertices on line " + std::to_string(lineNo));
            s.faceSizes.push_back(n);
        } else if (kw == "t") {
            Tag t;
            std::string counts;
            if (!(ls >> t.name >> counts)) die("bad t line " + std::to_string(lineNo));
            int ni = 0, nf = 0, ns = 0;
            if (std::sscanf(counts.c_str(), "%d/%d/%d", &ni, &nf, &ns) != 3)
                die("bad t counts on line " + std::to_string(lineNo));
            for (int i = 0; i < ni; ++i) { int v; if (!(ls >> v)) die("t ints, line " + std::to_string(lineNo)); t.ints.push_back(v); }
            for (int i = 0; i < nf; ++i) { double v; if (!(ls >> v)) die("t floats, line " + std::to_string(lineNo)); t.floats.push_back(v); }
            for (int i = 0; i < ns; ++i) { std::string v; if (!(ls >> v)) die("t strings, line " + std::to_string(lineNo)); t.strings.push_back(v); }
            s.tags.push_back(t);
        }
        // vt, vn, g, s, o, usemtl, #... : ignored
    }
    for (int v : s.faceVerts)
        if (v < 0 || v >= (int)(s.verts.size() / 3)) die("face vertex index out of range");
    return s;
}

// ---------------------------------------------------------------- messages from Far

std::vector<std::string> g_messages;

bool g_quiet = false;   // messages of the padded rebuild repeat those of the first build

void onError(Far::ErrorType, const char * msg) { if (!g_quiet) g_messages.push_back(std::string("error: ") + msg); }
void onWarning(const char * msg) { if (!g_quiet) g_messages.push_back(std::string("warning: ") + msg); }

// ---------------------------------------------------------------- number output

void putNum(std::string & out, double x) {
    // shortest representation that round-trips to the same double
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof(buf), x);
    out.append(buf, r.ptr);
}

std::string oneLine(std::string s) {
    for (char & c : s) if (c == '\n' || c == '\r') c = ' ';
    return s;
}


// ---------------------------------------------------------------- refiner construction

struct MeshInput {
    std::vector<double> verts;          // xyz
    std::vector<int> faceSizes;
    std::vector<int> faceVerts;
    std::vector<int> creasePairs;
    std::vector<float> creaseWeights;
    std::vector<int> cornerVerts;
    std::vector<float> cornerWeights;
    std::vector<int> holes;
};

std::unique_ptr<Far::TopologyRefiner> createRefiner(MeshInput const & m, Sdc::Options const & opts) {
    Far::TopologyDescriptor desc;
    desc.numVertices = (int)(m.verts.size() / 3);
    desc.numFaces = (int)m.faceSizes.size();
    desc.numVertsPerFace = m.faceSizes.data();
    desc.vertIndicesPerFace = m.faceVerts.data();
    desc.numCreases = (int)m.creaseWeights.size();
    desc.creaseVertexIndexPairs = m.creasePairs.empty() ? nullptr : m.creasePairs.data();
    desc.creaseWeights = m.creaseWeights.empty() ? nullptr : m.creaseWeights.data();
    desc.numCorners = (int)m.cornerWeights.size();
    desc.cornerVertexIndices = m.cornerVerts.empty() ? nullptr : m.cornerVerts.data();
    desc.cornerWeights = m.cornerWeights.empty() ? nullptr : m.cornerWeights.data();
    desc.numHoles = (int)m.holes.size();
    desc.holeIndices = m.holes.empty() ? nullptr : m.holes.data();
    desc.isLeftHanded = false;
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    return std::unique_ptr<Far::TopologyRefiner>(
        Factory::Create(desc, Factory::Options(g_scheme, opts)));
}

// PrimvarRefinerReal::Limit() sizes its index and weight buffers from the last level's
// maximum valence (edges per vertex) and assumes that no vertex has more incident faces
// than that.  Non-manifold vertices can (catmark_nonman_edge100: a level-1 vertex with 102
// edges and 200 faces), and Limit(pos, du, dv) then writes past its heap buffer.  The
// remedy here uses only the public API: append a disjoint dummy component -- a closed fan
// of K quads around one centre vertex, whose valence stays K at every level -- so that the
// level's maximum valence is >= K >= the largest face count.  Being disjoint, the dummy
// changes nothing for the real vertices; its vertices and faces are removed from the output
// (they come last in every block, so the compacted order equals the unpadded order; the
// --pad option checks exactly that).
void padMesh(MeshInput & m, int k) {
    int base = (int)(m.verts.size() / 3);
    if (g_scheme == Sdc::SCHEME_LOOP) {
        // Loop: a closed fan of K triangles (centre + K rim vertices)
        m.verts.push_back(1000.0); m.verts.push_back(0.0); m.verts.push_back(0.0);
        for (int i = 0; i < k; ++i) {
            double a = 2.0 * M_PI * i / k;
            m.verts.push_back(1000.0 + std::cos(a));
            m.verts.push_back(std::sin(a));
            m.verts.push_back(0.0);
        }
        for (int i = 0; i < k; ++i) {
            m.faceSizes.push_back(3);
            m.faceVerts.push_back(base);
            m.faceVerts.push_back(base + 1 + i);
            m.faceVerts.push_back(base + 1 + (i + 1) % k);
        }
        return;
    }
    m.verts.push_back(1000.0); m.verts.push_back(0.0); m.verts.push_back(0.0);   // centre
    for (int i = 0; i < 2 * k; ++i) {
        double a = 2.0 * M_PI * i / (2.0 * k), r = (i % 2) ? 1.0 : 0.5;
        m.verts.push_back(1000.0 + r * std::cos(a));
        m.verts.push_back(r * std::sin(a));
        m.verts.push_back(0.0);
    }
    for (int i = 0; i < k; ++i) {
        m.faceSizes.push_back(4);
        m.faceVerts.push_back(base);
        m.faceVerts.push_back(base + 1 + 2 * i);
        m.faceVerts.push_back(base + 1 + 2 * i + 1);
        m.faceVerts.push_back(base + 1 + (2 * i + 2) % (2 * k));
    }
}

} // namespace

int main(int argc, char ** argv) {
    int forcePad = 0;
    std::string schemeName = "catmark";
    for (bool more = true; more && argc >= 3;) {
        more = false;
        std::string flag = argv[argc - 2];
        if (flag == "--pad") {
            forcePad = std::atoi(argv[argc - 1]);
            argc -= 2;
            more = true;
        } else if (flag == "--scheme") {
            schemeName = argv[argc - 1];
            argc -= 2;
            more = true;
        }
    }
    if (argc < 5 || argc > 6 || (schemeName != "catmark" && schemeName != "loop")) {
        std::cerr << "usage: osd_reference SHAPE.obj LEVEL uniform|chaikin OUT.txt [NAME] [--scheme catmark|loop] [--pad K]\n";
        return 1;
    }
    g_scheme = (schemeName == "loop") ? Sdc::SCHEME_LOOP : Sdc::SCHEME_CATMARK;
    std::string objPath = argv[1];
    int maxLevel = std::atoi(argv[2]);
    std::string method = argv[3];
    std::string outPath = argv[4];
    std::string name;
    if (argc == 6) name = argv[5];
    else {
        name = objPath.substr(objPath.find_last_of('/') + 1);
        if (name.size() > 4 && name.substr(name.size() - 4) == ".obj") name.resize(name.size() - 4);
    }
    if (maxLevel < 1 || maxLevel > 10) die("LEVEL must be 1..10");
    if (method != "uniform" && method != "chaikin") die("method must be uniform or chaikin");

    Far::SetErrorCallback(onError);
    Far::SetWarningCallback(onWarning);

    Shape shape = readObj(objPath);
    int nCtrlVerts = (int)(shape.verts.size() / 3);
    int nCtrlFaces = (int)shape.faceSizes.size();

    // ---- tags
    std::vector<int> creasePairs;
    std::vector<float> creaseWeights;
    std::vector<int> cornerVerts;
    std::vector<float> cornerWeights;
    std::vector<int> holes;
    std::string boundaryDesc = "edge-and-corner(default)";
    std::string triDesc = "catmark(default)";
    std::string creaseTag = "none";
    std::set<std::string> ignoredTags;
    Sdc::Options::VtxBoundaryInterpolation vtxBoundary = Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
    Sdc::Options::TriangleSubdivision triSub = Sdc::Options::TRI_SUB_CATMARK;

    for (Tag const & t : shape.tags) {
        if (t.name == "crease") {
            if (t.ints.size() < 2 || t.floats.empty()) die("crease tag needs >= 2 ints and >= 1 float");
            size_t nPairs = t.ints.size() / 2;
            for (size_t k = 0; k < nPairs; ++k) {
                double w = (t.floats.size() >= nPairs) ? t.floats[k] : t.floats[0];
                creasePairs.push_back(t.ints[2 * k]);
                creasePairs.push_back(t.ints[2 * k + 1]);
                creaseWeights.push_back((float)std::max(0.0, w));
            }
        } else if (t.name == "corner") {
            if (t.ints.empty() || t.floats.empty()) die("corner tag needs >= 1 int and >= 1 float");
            for (size_t k = 0; k < t.ints.size(); ++k) {
                double w = (t.floats.size() >= t.ints.size()) ? t.floats[k] : t.floats[0];
                cornerVerts.push_back(t.ints[k]);
                cornerWeights.push_back((float)std::max(0.0, w));
            }
        } else if (t.name == "hole") {
            for (int f : t.ints) {
                if (f < 0 || f >= nCtrlFaces) die("hole face index out of range");
                holes.push_back(f);
            }
        } else if (t.name == "interpolateboundary") {
            if (t.ints.empty()) die("interpolateboundary tag needs an int");
            switch (t.ints[0]) {
                case 0: vtxBoundary = Sdc::Options::VTX_BOUNDARY_NONE; boundaryDesc = "none(tag)"; break;
                case 1: vtxBoundary = Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER; boundaryDesc = "edge-and-corner(tag)"; break;
                case 2: vtxBoundary = Sdc::Options::VTX_BOUNDARY_EDGE_ONLY; boundaryDesc = "edge-only(tag)"; break;
                default: die("bad interpolateboundary value");
            }
        } else if (t.name == "creasemethod") {
            creaseTag = t.strings.empty() ? "?" : t.strings[0];
        } else if (t.name == "smoothtriangles") {
            std::string v = t.strings.empty() ? "" : t.strings[0];
            if (v == "smooth") { triSub = Sdc::Options::TRI_SUB_SMOOTH; triDesc = "smooth(tag)"; }
            else if (v == "catmark") { triSub = Sdc::Options::TRI_SUB_CATMARK; triDesc = "catmark(tag)"; }
            else die("bad smoothtriangles value");
        } else {
            ignoredTags.insert(t.name);
        }
    }
    for (int v : creasePairs) if (v < 0 || v >= nCtrlVerts) die("crease vertex index out of range");
    for (int v : cornerVerts) if (v < 0 || v >= nCtrlVerts) die("corner vertex index out of range");

    // ---- mesh + options
    MeshInput mesh;
    mesh.verts = shape.verts;
    mesh.faceSizes = shape.faceSizes;
    mesh.faceVerts = shape.faceVerts;
    mesh.creasePairs = creasePairs;
    mesh.creaseWeights = creaseWeights;
    mesh.cornerVerts = cornerVerts;
    mesh.cornerWeights = cornerWeights;
    mesh.holes = holes;

    Sdc::Options opts;
    opts.SetVtxBoundaryInterpolation(vtxBoundary);
    opts.SetCreasingMethod(method == "chaikin" ? Sdc::Options::CREASE_CHAIKIN : Sdc::Options::CREASE_UNIFORM);
    opts.SetTriangleSubdivision(triSub);

    std::unique_ptr<Far::TopologyRefiner> refiner = createRefiner(mesh, opts);
    if (!refiner) {
        for (auto const & m : g_messages) std::cerr << "osd_reference: OpenSubdiv " << m << "\n";
        die("OpenSubdiv refused the shape " + objPath);
    }

    // ---- level-0 facts
    int nonmanVerts0 = 0, nonmanEdges0 = 0, missingCreaseEdges = 0, nCtrlEdges = 0;
    {
        Far::TopologyLevel const & base = refiner->GetLevel(0);
        for (int v = 0; v < base.GetNumVertices(); ++v) nonmanVerts0 += base.IsVertexNonManifold(v) ? 1 : 0;
        for (int e = 0; e < base.GetNumEdges(); ++e) nonmanEdges0 += base.IsEdgeNonManifold(e) ? 1 : 0;
        for (size_t k = 0; k < creaseWeights.size(); ++k)
            if (base.FindEdge(creasePairs[2 * k], creasePairs[2 * k + 1]) == Far::INDEX_INVALID) ++missingCreaseEdges;
        nCtrlEdges = base.GetNumEdges();
    }

    // ---- refine
    Far::TopologyRefiner::UniformOptions uo(maxLevel);
    uo.orderVerticesFromFacesFirst = false;
    uo.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uo);

    int maxValenceN = 0, maxFacesN = 0, moreFacesThanEdgesN = 0;
    {
        Far::TopologyLevel const & last = refiner->GetLevel(maxLevel);
        for (int v = 0; v < last.GetNumVertices(); ++v) {
            int ne = last.GetVertexEdges(v).size(), nfv = last.GetVertexFaces(v).size();
            maxValenceN = std::max(maxValenceN, ne);
            maxFacesN = std::max(maxFacesN, nfv);
            moreFacesThanEdgesN += (nfv > ne) ? 1 : 0;
        }
    }

    // ---- pad with a disjoint dummy component where Limit() would overflow (see padMesh)
    int padK = 0;
    if (maxFacesN > maxValenceN) padK = maxFacesN;
    if (forcePad > 0) padK = std::max(padK, forcePad);
    MeshInput padded;
    MeshInput const * used = &mesh;
    if (padK > 0) {
        padded = mesh;
        padMesh(padded, padK);
        used = &padded;
        g_quiet = true;
        refiner = createRefiner(padded, opts);
        g_quiet = false;
        if (!refiner) die("OpenSubdiv refused the padded shape " + objPath);
        refiner->RefineUniform(uo);
    }

    // ---- interpolate level by level, then the limit at the last level
    int nAllCtrl = (int)(used->verts.size() / 3);
    std::vector<std::vector<Point3>> levels(maxLevel + 1);
    levels[0].resize(nAllCtrl);
    for (int v = 0; v < nAllCtrl; ++v)
        for (int c = 0; c < 3; ++c) levels[0][v].p[c] = used->verts[3 * v + c];
    Far::PrimvarRefinerReal<double> primvar(*refiner);
    for (int l = 1; l <= maxLevel; ++l) {
        levels[l].resize(refiner->GetLevel(l).GetNumVertices());
        Point3 const * src = levels[l - 1].data();
        Point3 * dst = levels[l].data();
        primvar.Interpolate(l, src, dst);
    }
    Far::TopologyLevel const & last = refiner->GetLevel(maxLevel);
    Far::TopologyLevel const & prev = refiner->GetLevel(maxLevel - 1);
    int nvAll = last.GetNumVertices(), nfAll = last.GetNumFaces();
    std::vector<Point3> lim(nvAll), du(nvAll), dv(nvAll);
    {
        Point3 const * src = levels[maxLevel].data();
        Point3 * pl = lim.data();
        Point3 * pu = du.data();
        Point3 * pv = dv.data();
        primvar.Limit(src, pl, pu, pv);
    }

    // ---- real (non-dummy) components per level, compacted indices (-1: dummy)
    std::vector<std::vector<int>> vmap(maxLevel + 1), fmap(maxLevel + 1);
    vmap[0].resize(nAllCtrl);
    for (int v = 0; v < nAllCtrl; ++v) vmap[0][v] = (v < nCtrlVerts) ? v : -1;
    fmap[0].resize(used->faceSizes.size());
    for (int f = 0; f < (int)fmap[0].size(); ++f) fmap[0][f] = (f < nCtrlFaces) ? f : -1;
    for (int l = 0; l < maxLevel; ++l) {
        Far::TopologyLevel const & L = refiner->GetLevel(l);
        Far::TopologyLevel const & C = refiner->GetLevel(l + 1);
        std::vector<char> vreal(C.GetNumVertices(), 0), freal(C.GetNumFaces(), 0);
        for (int v = 0; v < L.GetNumVertices(); ++v)
            if (vmap[l][v] >= 0) vreal[L.GetVertexChildVertex(v)] = 1;
        for (int f = 0; f < L.GetNumFaces(); ++f) {
            if (fmap[l][f] < 0) continue;
            if (g_scheme != Sdc::SCHEME_LOOP) vreal[L.GetFaceChildVertex(f)] = 1;   // Loop has no face-vertices
            for (int cf : L.GetFaceChildFaces(f)) freal[cf] = 1;
        }
        for (int e = 0; e < L.GetNumEdges(); ++e) {
            Far::ConstIndexArray ev = L.GetEdgeVertices(e);
            if (vmap[l][ev[0]] >= 0 && vmap[l][ev[1]] >= 0) vreal[L.GetEdgeChildVertex(e)] = 1;
        }
        int n = 0;
        vmap[l + 1].resize(vreal.size());
        for (size_t v = 0; v < vreal.size(); ++v) vmap[l + 1][v] = vreal[v] ? n++ : -1;
        n = 0;
        fmap[l + 1].resize(freal.size());
        for (size_t f = 0; f < freal.size(); ++f) fmap[l + 1][f] = freal[f] ? n++ : -1;
    }
    std::vector<int> const & vm = vmap[maxLevel];
    std::vector<int> const & fm = fmap[maxLevel];
    std::vector<int> const & vmPrev = vmap[maxLevel - 1];
    std::vector<int> const & fmPrev = fmap[maxLevel - 1];

    // ---- parent of each vertex of the last level (in the level before), compacted indices
    std::vector<int> ptype(nvAll, -1), p0(nvAll, -1), p1(nvAll, -1);
    int nv = 0;
    for (int v = 0; v < nvAll; ++v) nv += (vm[v] >= 0) ? 1 : 0;
    int vBlk[3][2] = {{nv, -1}, {nv, -1}, {nv, -1}};  // min/max child index per parent type
    auto note = [&](int child, int type, int a, int b) {
        if (child < 0 || child >= nvAll || vm[child] < 0) return;
        ptype[child] = type; p0[child] = a; p1[child] = b;
        vBlk[type][0] = std::min(vBlk[type][0], vm[child]);
        vBlk[type][1] = std::max(vBlk[type][1], vm[child]);
    };
    for (int v = 0; v < prev.GetNumVertices(); ++v) note(prev.GetVertexChildVertex(v), 0, vmPrev[v], -1);
    if (g_scheme != Sdc::SCHEME_LOOP)
        for (int f = 0; f < prev.GetNumFaces(); ++f) note(prev.GetFaceChildVertex(f), 1, fmPrev[f], -1);
    for (int e = 0; e < prev.GetNumEdges(); ++e) {
        Far::ConstIndexArray ev = prev.GetEdgeVertices(e);
        note(prev.GetEdgeChildVertex(e), 2, vmPrev[ev[0]], vmPrev[ev[1]]);
    }

    int nf = 0, nHoleFaces = 0, nonmanVertsN = 0, degenerateN = 0;
    for (int f = 0; f < nfAll; ++f) {
        if (fm[f] < 0) continue;
        ++nf;
        nHoleFaces += last.IsFaceHole(f) ? 1 : 0;
    }
    for (int v = 0; v < nvAll; ++v) {
        if (vm[v] < 0) continue;
        nonmanVertsN += last.IsVertexNonManifold(v) ? 1 : 0;
        double const * a = du[v].p, * b = dv[v].p;
        double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
        degenerateN += (cx * cx + cy * cy + cz * cz == 0.0) ? 1 : 0;
    }

    // ---- write
    std::string out;
    out.reserve((size_t)nv * 300 + (size_t)nf * 40 + 4096);
    auto line = [&](std::string const & s) { out += s; out += '\n'; };
    auto I = [](long long x) { return std::to_string(x); };
    line("# semisharp osd-golden format 1, written by tools/osd_reference/osd_reference.cpp");
    line("# opensubdiv=" + I(OPENSUBDIV_VERSION_MAJOR) + "." + I(OPENSUBDIV_VERSION_MINOR) + "." + I(OPENSUBDIV_VERSION_PATCH) +
         " api=Far::TopologyRefiner::RefineUniform(fullTopologyInLastLevel)+Far::PrimvarRefinerReal<double>::Interpolate+Limit(pos,du,dv)");
    line("# shape=" + name);
    line("# scheme=" + schemeName + " level=" + I(maxLevel) + " boundary=" + boundaryDesc +
         " crease-method=" + method + "(cmdline) creasemethod-tag=" + creaseTag +
         " tri-sub=" + triDesc + " left-handed=0 order=vertices-first");
    line("# control_vertices " + I(nCtrlVerts) + " control_faces " + I(nCtrlFaces) + " control_edges " + I(nCtrlEdges));
    line("# creases " + I(creaseWeights.size()) + " creases_without_edge " + I(missingCreaseEdges) +
         " corners " + I(cornerWeights.size()) + " holes " + I(holes.size()));
    line("# nonmanifold " + I((nonmanVerts0 + nonmanEdges0) ? 1 : 0) + " nonmanifold_control_vertices " + I(nonmanVerts0) +
         " nonmanifold_control_edges " + I(nonmanEdges0) + " nonmanifold_refined_vertices " + I(nonmanVertsN));
    {
        std::string ig;
        for (auto const & s : ignoredTags) { if (!ig.empty()) ig += ","; ig += s; }
        line("# ignored_tags " + (ig.empty() ? std::string("-") : ig));
    }
    for (auto const & m : g_messages) line("# osd_message " + oneLine(m));
    line("# limit_stats max_valence " + I(maxValenceN) + " max_vertex_faces " + I(maxFacesN) +
         " vertices_more_faces_than_edges " + I(moreFacesThanEdgesN) + " degenerate_du_x_dv " + I(degenerateN) +
         " limit_padding " + I(padK));
    if (padK > 0)
        line("# limit_padding: a disjoint fan of " + I(padK) + " quads was appended to the control mesh so that"
             " Limit()'s buffers (sized by max valence) hold the largest vertex face count; it is not in the output");
    line("# refined_vertices " + I(nv) + " refined_faces " + I(nf) + " hole_faces " + I(nHoleFaces));
    line("# vertex blocks (0-based): from-vertices [" + I(vBlk[0][0]) + "," + I(vBlk[0][1] + 1) +
         ") from-faces [" + I(vBlk[1][0]) + "," + I(vBlk[1][1] + 1) +
         ") from-edges [" + I(vBlk[2][0]) + "," + I(vBlk[2][1] + 1) + ")");
    line("# V columns: x y z lx ly lz dux duy duz dvx dvy dvz rule boundary nonmanifold valence nfaces semisharp infsharp sharpness semisharp_edges infsharp_edges ptype p0 p1");
    line("# F columns: face_index nverts v0 v1 ... (hole faces omitted; face_index counts all faces of the level)");
    line("# E columns: v0 v1 sharpness, for every edge of the level with sharpness > 0 (10 = infinitely sharp;"
         " boundary and non-manifold edges are infinitely sharp in OpenSubdiv)");
    line("V " + I(nv));
    for (int v = 0; v < nvAll; ++v) {
        if (vm[v] < 0) continue;
        Point3 const * vecs[4] = {&levels[maxLevel][v], &lim[v], &du[v], &dv[v]};
        bool firstNum = true;
        for (Point3 const * q : vecs)
            for (int c = 0; c < 3; ++c) {
                if (!firstNum) out += ' ';
                firstNum = false;
                putNum(out, q->p[c]);
            }
        out += ' '; out += I((int)last.GetVertexRule(v));
        out += ' '; out += last.IsVertexBoundary(v) ? '1' : '0';
        out += ' '; out += last.IsVertexNonManifold(v) ? '1' : '0';
        out += ' '; out += I(last.GetVertexEdges(v).size());
        out += ' '; out += I(last.GetVertexFaces(v).size());
        out += ' '; out += last.IsVertexSemiSharp(v) ? '1' : '0';
        out += ' '; out += last.IsVertexInfSharp(v) ? '1' : '0';
        out += ' '; putNum(out, (double)last.GetVertexSharpness(v));
        {
            int nSemi = 0, nInf = 0;
            for (int e : last.GetVertexEdges(v)) {
                nSemi += last.IsEdgeSemiSharp(e) ? 1 : 0;
                nInf += last.IsEdgeInfSharp(e) ? 1 : 0;
            }
            out += ' '; out += I(nSemi);
            out += ' '; out += I(nInf);
        }
        out += ' '; out += I(ptype[v]);
        out += ' '; out += I(p0[v]);
        out += ' '; out += I(p1[v]);
        out += '\n';
    }
    line("F " + I(nf - nHoleFaces));
    for (int f = 0; f < nfAll; ++f) {
        if (fm[f] < 0 || last.IsFaceHole(f)) continue;
        Far::ConstIndexArray fv = last.GetFaceVertices(f);
        out += I(fm[f]);
        out += ' '; out += I(fv.size());
        for (int i = 0; i < fv.size(); ++i) { out += ' '; out += I(vm[fv[i]]); }
        out += '\n';
    }
    {
        std::string edges;
        int nSharp = 0;
        for (int e = 0; e < last.GetNumEdges(); ++e) {
            Far::ConstIndexArray ev = last.GetEdgeVertices(e);
            if (vm[ev[0]] < 0 || vm[ev[1]] < 0) continue;
            float sh = last.GetEdgeSharpness(e);
            if (!(sh > 0.0f)) continue;
            ++nSharp;
            edges += I(vm[ev[0]]); edges += ' '; edges += I(vm[ev[1]]); edges += ' ';
            putNum(edges, (double)sh);
            edges += '\n';
        }
        line("E " + I(nSharp));
        out += edges;
    }
    FILE * fp = std::fopen(outPath.c_str(), "wb");
    if (!fp) die("cannot write " + outPath);
    std::fwrite(out.data(), 1, out.size(), fp);
    std::fclose(fp);
    for (auto const & m : g_messages) std::cerr << "osd_reference: " << name << ": OpenSubdiv " << m << "\n";
    return 0;
}
