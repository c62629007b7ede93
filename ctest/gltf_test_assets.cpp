// Test glTF writer and test trees; see gltf_test_assets.h.
#include "gltf_test_assets.h"

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace canopy::test {

namespace fs = std::filesystem;

void writeBytes(const fs::path& path, const void* data, size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), std::streamsize(size));
}

std::vector<uint8_t> readBytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

json readGltfJson(const fs::path& path) {
    const std::vector<uint8_t> b = readBytes(path);
    if (b.size() >= 20 && std::equal(b.begin(), b.begin() + 4, "glTF")) {
        const uint32_t length = uint32_t(b[12]) | uint32_t(b[13]) << 8 | uint32_t(b[14]) << 16 | uint32_t(b[15]) << 24;
        return json::parse(b.begin() + 20, b.begin() + 20 + std::min<size_t>(length, b.size() - 20));
    }
    return json::parse(b.begin(), b.end());
}

namespace {

uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc = 0) {
    crc = ~crc;
    for (size_t i = 0; i < n; ++i) {
        crc ^= data[i];
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}
void putBE32(std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
}

// A small deterministic generator (the tests own their randomness).
struct Lcg {
    uint32_t state;
    float uniform() {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / float(1u << 24);
    }
    float uniform(float a, float b) { return a + (b - a) * uniform(); }
};

}  // namespace

std::vector<uint8_t> encodePng(uint32_t w, uint32_t h, const std::vector<uint8_t>& rgba) {
    std::vector<uint8_t> raw;
    for (uint32_t y = 0; y < h; ++y) {
        raw.push_back(0);  // filter: none
        raw.insert(raw.end(), rgba.begin() + y * w * 4, rgba.begin() + (y + 1) * w * 4);
    }
    std::vector<uint8_t> z = {0x78, 0x01};
    for (size_t off = 0; off < raw.size() || off == 0; off += 65535) {
        const size_t len = std::min<size_t>(65535, raw.size() - off);
        z.push_back(off + len >= raw.size() ? 1 : 0);
        z.push_back(uint8_t(len));
        z.push_back(uint8_t(len >> 8));
        z.push_back(uint8_t(~len));
        z.push_back(uint8_t(~len >> 8));
        z.insert(z.end(), raw.begin() + off, raw.begin() + off + len);
        if (raw.empty()) break;
    }
    uint32_t a = 1, b = 0;
    for (uint8_t c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
    putBE32(z, (b << 16) | a);
    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    auto chunk = [&](const char* type, const std::vector<uint8_t>& data) {
        putBE32(png, uint32_t(data.size()));
        std::vector<uint8_t> td(type, type + 4);
        td.insert(td.end(), data.begin(), data.end());
        png.insert(png.end(), td.begin(), td.end());
        putBE32(png, crc32(td.data(), td.size()));
    };
    std::vector<uint8_t> ihdr;
    putBE32(ihdr, w);
    putBE32(ihdr, h);
    ihdr.insert(ihdr.end(), {8, 6, 0, 0, 0});
    chunk("IHDR", ihdr);
    chunk("IDAT", z);
    chunk("IEND", {});
    return png;
}

std::vector<uint8_t> glbBytes(json doc, const std::vector<uint8_t>& bin) {
    doc["buffers"] = json::array({json{{"byteLength", bin.size()}}});
    std::string js = doc.dump();
    while (js.size() % 4) js.push_back(' ');
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> out;
    auto u32 = [&](uint32_t x) {
        for (int s = 0; s < 32; s += 8) out.push_back(uint8_t(x >> s));
    };
    out.insert(out.end(), {'g', 'l', 'T', 'F'});
    u32(2);
    u32(uint32_t(12 + 8 + js.size() + 8 + b.size()));
    u32(uint32_t(js.size()));
    out.insert(out.end(), {'J', 'S', 'O', 'N'});
    out.insert(out.end(), js.begin(), js.end());
    u32(uint32_t(b.size()));
    out.insert(out.end(), {'B', 'I', 'N', 0});
    out.insert(out.end(), b.begin(), b.end());
    return out;
}

// ---- GltfBuilder ----

int GltfBuilder::view(const void* data, size_t size, int target, int stride) {
    while (bin.size() % 4) bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (target) v["target"] = target;
    if (stride) v["byteStride"] = stride;
    const auto* b = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), b, b + size);
    doc["bufferViews"].push_back(v);
    return int(doc["bufferViews"].size() - 1);
}

int GltfBuilder::accessor(int bufferView, int componentType, size_t count, const char* type) {
    doc["accessors"].push_back({{"bufferView", bufferView}, {"componentType", componentType}, {"count", count}, {"type", type}});
    return int(doc["accessors"].size() - 1);
}

int GltfBuilder::floats(const std::vector<float>& v, const char* type, int comps) {
    const int a = accessor(view(v.data(), v.size() * 4, 34962), 5126, v.size() / size_t(comps), type);
    if (std::string(type) == "VEC3" && !v.empty()) {
        json mn = json::array(), mx = json::array();
        for (int k = 0; k < 3; ++k) {
            float lo = INFINITY, hi = -INFINITY;
            for (size_t i = size_t(k); i < v.size(); i += 3) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
            mn.push_back(lo);
            mx.push_back(hi);
        }
        doc["accessors"][size_t(a)]["min"] = mn;
        doc["accessors"][size_t(a)]["max"] = mx;
    }
    return a;
}

int GltfBuilder::indices(const std::vector<uint32_t>& idx) {
    return accessor(view(idx.data(), idx.size() * 4, 34963), 5125, idx.size(), "SCALAR");
}
int GltfBuilder::indices(const std::vector<uint16_t>& idx) {
    return accessor(view(idx.data(), idx.size() * 2, 34963), 5123, idx.size(), "SCALAR");
}
int GltfBuilder::indices(const std::vector<uint8_t>& idx) { return accessor(view(idx.data(), idx.size(), 34963), 5121, idx.size(), "SCALAR"); }

int GltfBuilder::material(json m) {
    doc["materials"].push_back(std::move(m));
    return int(doc["materials"].size() - 1);
}

int GltfBuilder::mesh(const std::string& name, json attributes, int indicesAccessor, int materialIndex, int mode) {
    json prim = {{"attributes", std::move(attributes)}};
    if (indicesAccessor >= 0) prim["indices"] = indicesAccessor;
    if (materialIndex >= 0) prim["material"] = materialIndex;
    if (mode >= 0) prim["mode"] = mode;
    doc["meshes"].push_back({{"name", name}, {"primitives", json::array({prim})}});
    return int(doc["meshes"].size() - 1);
}

int GltfBuilder::node(json n, bool root) {
    doc["nodes"].push_back(std::move(n));
    const int i = int(doc["nodes"].size() - 1);
    if (root) doc["scenes"][0]["nodes"].push_back(i);
    return i;
}

int GltfBuilder::embeddedPngTexture(const std::vector<uint8_t>& png) {
    if (!doc.contains("images")) doc["images"] = json::array(), doc["textures"] = json::array();
    doc["images"].push_back({{"bufferView", view(png.data(), png.size())}, {"mimeType", "image/png"}});
    doc["textures"].push_back({{"source", doc["images"].size() - 1}});
    return int(doc["textures"].size() - 1);
}

fs::path GltfBuilder::write(const fs::path& dir, const std::string& name, bool glb) const {
    json d = doc;
    if (d["materials"].empty()) d.erase("materials");
    if (d["accessors"].empty()) d.erase("accessors"), d.erase("bufferViews");
    const fs::path path = dir / name;
    if (glb) {
        const std::vector<uint8_t> out = glbBytes(d, bin);
        writeBytes(path, out.data(), out.size());
    } else {
        const std::string binName = name + ".bin";
        writeBytes(dir / binName, bin.data(), bin.size());
        d["buffers"] = json::array({json{{"byteLength", bin.size()}, {"uri", binName}}});
        const std::string text = d.dump(1);
        writeBytes(path, text.data(), text.size());
    }
    return path;
}

// ---- meshes ----

json MeshData::attributes(GltfBuilder& b) const {
    json a = {{"POSITION", b.floats(positions, "VEC3", 3)}};
    if (!normals.empty()) a["NORMAL"] = b.floats(normals, "VEC3", 3);
    if (!uvs.empty()) a["TEXCOORD_0"] = b.floats(uvs, "VEC2", 2);
    return a;
}

namespace {

void push(std::vector<float>& v, glm::vec3 p) { v.insert(v.end(), {p.x, p.y, p.z}); }

}  // namespace

MeshData leafCards(uint32_t count, glm::vec3 centre, glm::vec3 radii, float size, uint32_t seed) {
    MeshData m;
    Lcg rng{seed * 747796405u + 2891336453u};
    for (uint32_t i = 0; i < count; ++i) {
        glm::vec3 p;
        do p = glm::vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        while (glm::dot(p, p) > 1.f);
        p = centre + p * radii;
        glm::vec3 n(rng.uniform(-1, 1), rng.uniform(-0.2f, 1), rng.uniform(-1, 1));
        n = glm::length(n) > 1e-3f ? glm::normalize(n) : glm::vec3(0, 1, 0);
        const glm::vec3 u = glm::normalize(std::fabs(n.y) < 0.9f ? glm::cross(n, glm::vec3(0, 1, 0)) : glm::cross(n, glm::vec3(1, 0, 0)));
        const glm::vec3 v = glm::cross(n, u);
        const float h = 0.5f * size;
        const uint32_t base = uint32_t(m.positions.size() / 3);
        for (glm::vec3 corner : {p - h * u - h * v, p + h * u - h * v, p + h * u + h * v, p - h * u + h * v}) push(m.positions, corner);
        for (int k = 0; k < 4; ++k) push(m.normals, n);
        m.uvs.insert(m.uvs.end(), {0, 1, 1, 1, 1, 0, 0, 0});
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    return m;
}

MeshData closedCylinder(glm::vec3 base, float height, float radius, int segments) {
    MeshData m;
    for (int ring = 0; ring < 2; ++ring)
        for (int s = 0; s < segments; ++s) {
            const float a = glm::two_pi<float>() * float(s) / float(segments);
            const float r = ring ? 0.5f * radius : radius;
            push(m.positions, base + glm::vec3(r * std::cos(a), ring ? height : 0.f, r * std::sin(a)));
            push(m.normals, glm::vec3(std::cos(a), 0, std::sin(a)));
        }
    const uint32_t n = uint32_t(segments);
    push(m.positions, base);
    push(m.normals, glm::vec3(0, -1, 0));
    push(m.positions, base + glm::vec3(0, height, 0));
    push(m.normals, glm::vec3(0, 1, 0));
    const uint32_t bottom = 2 * n, top = 2 * n + 1;
    for (uint32_t s = 0; s < n; ++s) {
        const uint32_t t = (s + 1) % n;
        m.indices.insert(m.indices.end(), {s, n + s, n + t, s, n + t, t});  // side, outward
        m.indices.insert(m.indices.end(), {bottom, s, t});                  // bottom cap
        m.indices.insert(m.indices.end(), {top, n + t, n + s});             // top cap
    }
    return m;
}

MeshData closedSphere(glm::vec3 centre, glm::vec3 radii, int rings, int segments) {
    MeshData m;
    push(m.positions, centre + glm::vec3(0, radii.y, 0));
    push(m.normals, glm::vec3(0, 1, 0));
    for (int r = 1; r < rings; ++r) {
        const float phi = glm::pi<float>() * float(r) / float(rings);
        for (int s = 0; s < segments; ++s) {
            const float th = glm::two_pi<float>() * float(s) / float(segments);
            const glm::vec3 d(std::sin(phi) * std::cos(th), std::cos(phi), std::sin(phi) * std::sin(th));
            push(m.positions, centre + d * radii);
            push(m.normals, d);
        }
    }
    push(m.positions, centre - glm::vec3(0, radii.y, 0));
    push(m.normals, glm::vec3(0, -1, 0));
    const uint32_t seg = uint32_t(segments), last = uint32_t(m.positions.size() / 3 - 1);
    const auto at = [&](int r, uint32_t s) { return 1 + uint32_t(r - 1) * seg + s % seg; };
    for (uint32_t s = 0; s < seg; ++s) m.indices.insert(m.indices.end(), {0, at(1, s + 1), at(1, s)});
    for (int r = 1; r + 1 < rings; ++r)
        for (uint32_t s = 0; s < seg; ++s)
            m.indices.insert(m.indices.end(), {at(r, s), at(r, s + 1), at(r + 1, s + 1), at(r, s), at(r + 1, s + 1), at(r + 1, s)});
    for (uint32_t s = 0; s < seg; ++s) m.indices.insert(m.indices.end(), {last, at(rings - 1, s), at(rings - 1, s + 1)});
    return m;
}

MeshData closedBox(glm::vec3 lo, glm::vec3 hi) {
    MeshData m;
    for (int i = 0; i < 8; ++i) push(m.positions, glm::vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z));
    m.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    return m;
}

MeshData heightGrid(float half, int n, float amplitude) {
    MeshData m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const float x = -half + 2 * half * float(i) / float(n), z = -half + 2 * half * float(j) / float(n);
            push(m.positions, glm::vec3(x, amplitude * std::sin(0.4f * x) * std::cos(0.3f * z), z));
            push(m.normals, glm::vec3(0, 1, 0));
            m.uvs.insert(m.uvs.end(), {float(i) / float(n), float(j) / float(n)});
        }
    const uint32_t row = uint32_t(n + 1);
    for (uint32_t j = 0; j < uint32_t(n); ++j)
        for (uint32_t i = 0; i < uint32_t(n); ++i) {
            const uint32_t a = j * row + i;
            m.indices.insert(m.indices.end(), {a, a + row, a + 1, a + 1, a + row, a + row + 1});
        }
    return m;
}

MeshData fromPrimitive(const scene::Primitive& p) {
    MeshData m;
    for (const glm::vec3& v : p.positions) push(m.positions, v);
    for (const glm::vec3& v : p.normals) push(m.normals, v);
    for (const glm::vec2& v : p.texcoords) m.uvs.insert(m.uvs.end(), {v.x, v.y});
    m.indices = p.indices;
    return m;
}

// ---- test trees ----

fs::path writeMadeUpTree(const fs::path& dir, const std::string& name, FoliageEvidence evidence, bool glb, bool terrain) {
    GltfBuilder b;
    b.doc["asset"]["copyright"] = "CC0 1.0, a Canopy test asset";
    const glm::vec3 crownCentre(0, 4, 0), crownRadii(2, 1.5f, 2);
    json leafMaterial = {{"name", "Material.001"}, {"doubleSided", true}};
    MeshData leaves = leafCards(300, crownCentre, crownRadii, 0.3f, 7);
    if (evidence == FoliageEvidence::AlphaTexture) {
        // A round leaf on a transparent card: alpha 0 outside a disc (about 40% of the card).
        const uint32_t size = 16;
        std::vector<uint8_t> rgba(size * size * 4);
        for (uint32_t y = 0; y < size; ++y)
            for (uint32_t x = 0; x < size; ++x) {
                const float dx = (float(x) + 0.5f) / float(size) - 0.5f, dy = (float(y) + 0.5f) / float(size) - 0.5f;
                uint8_t* t = &rgba[(y * size + x) * 4];
                t[0] = 40, t[1] = 120, t[2] = 30, t[3] = dx * dx + dy * dy < 0.2f ? 255 : 0;
            }
        leafMaterial["alphaMode"] = "MASK";
        leafMaterial["pbrMetallicRoughness"] = {{"baseColorTexture", {{"index", b.embeddedPngTexture(encodePng(size, size, rgba))}}}};
    } else if (evidence == FoliageEvidence::DiffuseTransmission) {
        leaves = closedSphere(crownCentre, crownRadii, 12, 16);  // a stylised crown: one closed blob
        leafMaterial["extensions"] = {{"KHR_materials_diffuse_transmission", {{"diffuseTransmissionFactor", 0.4}}}};
        b.doc["extensionsUsed"] = {"KHR_materials_diffuse_transmission"};
    }
    const int m0 = b.material(leafMaterial);
    const int m1 = b.material({{"name", "Material.002"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.3, 0.2, 0.1, 1}}}}});
    const int m2 = b.material({{"name", "Material.003"}});
    const int m3 = b.material({{"name", "Material.004"}});
    const MeshData trunk = closedCylinder(glm::vec3(0), 4.2f, 0.2f, 12);
    const MeshData ground = terrain ? heightGrid(20.f, 30, 1.5f) : heightGrid(8.f, 1, 0.f);
    const MeshData rock = closedBox(glm::vec3(5, 0, 5), glm::vec3(5.6f, 0.5f, 5.5f));
    int i = 0;
    const std::pair<const MeshData*, int> parts[] = {{&leaves, m0}, {&trunk, m1}, {&ground, m2}, {&rock, m3}};
    for (const auto& [mesh, material] : parts) {
        const std::string object = "Object_" + std::to_string(i++);
        b.node({{"name", object}, {"mesh", b.mesh(object, mesh->attributes(b), b.indices(mesh->indices), material)}}, true);
    }
    return b.write(dir, name, glb);
}

fs::path writeProceduralTreeAsGltf(const fs::path& dir, const std::string& name, bool glb, uint32_t leafCount) {
    scene::ProceduralTreeParams params;
    params.leafCount = leafCount;
    const scene::Scene s = scene::makeProceduralTree(params);
    GltfBuilder b;
    for (size_t mi = 0; mi < s.materials.size(); ++mi) {
        const scene::Material& m = s.materials[mi];
        b.material({{"name", "Material." + std::to_string(100 + mi)},
                    {"doubleSided", m.doubleSided},
                    {"pbrMetallicRoughness", {{"baseColorFactor", {m.baseColor.r, m.baseColor.g, m.baseColor.b, m.baseColor.a}}}}});
    }
    for (size_t pi = 0; pi < s.primitives.size(); ++pi) {
        const scene::Primitive& p = s.primitives[pi];
        const std::string object = "Object_" + std::to_string(pi);
        const MeshData m = fromPrimitive(p);
        b.node({{"name", object}, {"mesh", b.mesh(object, m.attributes(b), b.indices(m.indices), p.material)}}, true);
    }
    return b.write(dir, name, glb);
}


std::vector<Placement> gridPlacements(int rows) {
    std::vector<Placement> out;
    for (int z = 0; z < rows; ++z)
        for (int x = 0; x < rows; ++x)
            out.push_back({glm::vec3(5.f * float(x) - 2.5f * float(rows - 1), 0.f, 5.f * float(z) - 2.5f * float(rows - 1)),
                           0.7f * float(x + 3 * z), 0.8f + 0.1f * float((x + z) % 4)});
    return out;
}

std::vector<Placement> squarePlacements(size_t count, float spacing) {
    const size_t columns = size_t(std::ceil(std::sqrt(double(count))));
    std::vector<Placement> out;
    out.reserve(count);
    for (size_t i = 0; i < count; ++i) {
        const size_t x = i % columns, z = i / columns;
        out.push_back({glm::vec3(spacing * float(x), 0.f, spacing * float(z)), 0.7f * float(x + 3 * z), 0.8f + 0.1f * float((x + z) % 4)});
    }
    return out;
}

std::filesystem::path writeInstancedForest(const std::filesystem::path& dir, const std::string& name, bool gpuInstancing,
                                           const std::vector<Placement>& trees) {
    InstancedForestLayout layout;
    layout.gpuInstancing = gpuInstancing;
    return writeInstancedForest(dir, name, trees, layout);
}

// One procedural tree (trunk + leaves) placed at every placement, on a ground: with a parent node per
// tree (node instancing) or with EXT_mesh_gpu_instancing on the trunk and leaves nodes.
std::filesystem::path writeInstancedForest(const std::filesystem::path& dir, const std::string& name, const std::vector<Placement>& trees,
                                           const InstancedForestLayout& layout) {
    scene::ProceduralTreeParams params;
    params.leafCount = layout.leaves;
    params.branchCount = layout.branches;
    params.ground = false;
    const scene::Scene tree = scene::makeProceduralTree(params);
    GltfBuilder b;
    for (const scene::Material& m : tree.materials)
        b.material({{"name", m.name},
                    {"doubleSided", m.doubleSided},
                    {"pbrMetallicRoughness", {{"baseColorFactor", {m.baseColor.r, m.baseColor.g, m.baseColor.b, m.baseColor.a}}}}});
    std::vector<int> meshes;
    for (const scene::Primitive& p : tree.primitives) {
        const MeshData m = fromPrimitive(p);
        meshes.push_back(b.mesh(p.name, m.attributes(b), b.indices(m.indices), p.material));
    }
    // Without an offset the forest's nodes are the scene's roots, as the older files had them.
    const bool parented = layout.parentOffset != glm::dvec3(0.0);
    json children = json::array();
    const auto add = [&](json n) { children.push_back(b.node(std::move(n), !parented)); };
    if (layout.gpuInstancing) {
        std::vector<float> t, r, s;
        t.reserve(3 * trees.size()), r.reserve(4 * trees.size()), s.reserve(3 * trees.size());
        for (const Placement& p : trees) {
            t.insert(t.end(), {p.at.x, p.at.y, p.at.z});
            r.insert(r.end(), {0.f, std::sin(0.5f * p.yaw), 0.f, std::cos(0.5f * p.yaw)});
            s.insert(s.end(), {p.scale, p.scale, p.scale});
        }
        const int ta = b.floats(t, "VEC3", 3), ra = b.floats(r, "VEC4", 4), sa = b.floats(s, "VEC3", 3);
        for (int mesh : meshes)
            add({{"mesh", mesh},
                 {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", ta}, {"ROTATION", ra}, {"SCALE", sa}}}}}}}});
        b.doc["extensionsUsed"] = json::array({"EXT_mesh_gpu_instancing"});
    } else {
        for (const Placement& p : trees) {
            json parts = json::array();
            for (int mesh : meshes) parts.push_back(b.node({{"mesh", mesh}}, false));
            add({{"translation", {p.at.x, p.at.y, p.at.z}},
                 {"rotation", {0.f, std::sin(0.5f * p.yaw), 0.f, std::cos(0.5f * p.yaw)}},
                 {"scale", {p.scale, p.scale, p.scale}},
                 {"children", parts}});
        }
    }
    if (layout.ground) {
        MeshData ground;
        ground.positions = {-20, 0, 20, 20, 0, 20, 20, 0, -20, -20, 0, -20};
        ground.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
        ground.indices = {0, 1, 2, 0, 2, 3};
        b.material({{"name", "ground"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.35, 0.33, 0.28, 1.0}}}}});
        add({{"mesh", b.mesh("ground", ground.attributes(b), b.indices(ground.indices), int(tree.materials.size()))}});
    }
    if (parented)
        b.node({{"translation", {layout.parentOffset.x, layout.parentOffset.y, layout.parentOffset.z}}, {"children", children}}, true);
    return b.write(dir, name, true);
}

}  // namespace canopy::test
