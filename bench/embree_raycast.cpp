// Ray-casting benchmark, the Embree 3 side (issue #5): reads the mesh and ray files written by
// `lumos-raycast gen` (bench/raycast/src/main.rs has the formats), builds an Embree scene over
// the mesh, traces the rays closest-hit on THREADS threads and writes per ray f32 t (inf on a
// miss) and u32 triangle index (0xffffffff on a miss), like `lumos-raycast trace`.
//
//   embree_raycast DIR RAYS OUT THREADS PACKET     PACKET = 1 (rtcIntersect1), 8 or 16
//
// Build: g++ -O2 -std=c++17 bench/embree_raycast.cpp -o embree_raycast -lembree3 -lpthread
// (Debian: apt-get install libembree-dev). bench/raycast.py builds and runs it.
#include <embree3/rtcore.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <thread>
#include <vector>

static std::vector<char> read_file(const std::string& path, const char* magic) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) { std::fprintf(stderr, "embree_raycast: cannot open %s\n", path.c_str()); std::exit(1); }
  std::fseek(f, 0, SEEK_END);
  long n = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  std::vector<char> b(n);
  if (std::fread(b.data(), 1, n, f) != size_t(n) || n < 8 || std::memcmp(b.data(), magic, 4) != 0) {
    std::fprintf(stderr, "embree_raycast: %s is not a %.4s file\n", path.c_str(), magic);
    std::exit(1);
  }
  std::fclose(f);
  return b;
}

static uint32_t u32_at(const std::vector<char>& b, size_t i) { uint32_t v; std::memcpy(&v, b.data() + i, 4); return v; }

int main(int argc, char** argv) {
  if (argc != 6) { std::fprintf(stderr, "usage: embree_raycast DIR RAYS OUT THREADS PACKET\n"); return 1; }
  std::string dir = argv[1];
  int threads = std::atoi(argv[4]), packet = std::atoi(argv[5]);
  if (packet != 1 && packet != 8 && packet != 16) { std::fprintf(stderr, "PACKET must be 1, 8 or 16\n"); return 1; }

  std::vector<char> mesh = read_file(dir + "/mesh.bin", "LMSH");
  uint32_t nv = u32_at(mesh, 4), nt = u32_at(mesh, 8);
  std::vector<char> rayfile = read_file(argv[2], "LRAY");
  uint32_t nr = u32_at(rayfile, 4);
  const float* rays = reinterpret_cast<const float*>(rayfile.data() + 8);

  std::string config = "threads=" + std::to_string(threads);
  RTCDevice device = rtcNewDevice(config.c_str());
  auto t0 = std::chrono::steady_clock::now();
  RTCScene scene = rtcNewScene(device);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree's own buffers (it pads the vertex buffer for its 16-byte loads).
  float* v = (float*)rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, nv);
  std::memcpy(v, mesh.data() + 12, size_t(nv) * 12);
  unsigned* idx = (unsigned*)rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
  std::memcpy(idx, mesh.data() + 12 + size_t(nv) * 12, size_t(nt) * 12);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<float> out_t(nr, std::numeric_limits<float>::infinity());
  std::vector<uint32_t> out_p(nr, 0xffffffffu);
  const uint32_t chunk = 1024;
  std::atomic<uint32_t> next{0};
  auto worker = [&]() {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (;;) {
      uint32_t begin = next.fetch_add(chunk);
      if (begin >= nr) break;
      uint32_t end = std::min(nr, begin + chunk);
      if (packet == 1) {
        for (uint32_t i = begin; i < end; ++i) {
          const float* r = rays + 6 * size_t(i);
          RTCRayHit rh;
          rh.ray.org_x = r[0]; rh.ray.org_y = r[1]; rh.ray.org_z = r[2];
          rh.ray.dir_x = r[3]; rh.ray.dir_y = r[4]; rh.ray.dir_z = r[5];
          rh.ray.tnear = 0.0f; rh.ray.tfar = std::numeric_limits<float>::infinity();
          rh.ray.mask = 0xffffffffu; rh.ray.flags = 0; rh.ray.time = 0.0f;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(scene, &ctx, &rh);
          if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) { out_t[i] = rh.ray.tfar; out_p[i] = rh.hit.primID; }
        }
      } else {
        for (uint32_t base = begin; base < end; base += packet) {
          alignas(64) int valid[16];
          alignas(64) RTCRayHit16 rh16;
          alignas(32) RTCRayHit8 rh8;
          for (int k = 0; k < packet; ++k) {
            uint32_t i = base + k;
            valid[k] = i < end ? -1 : 0;
            const float* r = rays + 6 * size_t(i < end ? i : begin);
            if (packet == 16) {
              rh16.ray.org_x[k] = r[0]; rh16.ray.org_y[k] = r[1]; rh16.ray.org_z[k] = r[2];
              rh16.ray.dir_x[k] = r[3]; rh16.ray.dir_y[k] = r[4]; rh16.ray.dir_z[k] = r[5];
              rh16.ray.tnear[k] = 0.0f; rh16.ray.tfar[k] = std::numeric_limits<float>::infinity();
              rh16.ray.mask[k] = 0xffffffffu; rh16.ray.flags[k] = 0; rh16.ray.time[k] = 0.0f;
              rh16.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            } else {
              rh8.ray.org_x[k] = r[0]; rh8.ray.org_y[k] = r[1]; rh8.ray.org_z[k] = r[2];
              rh8.ray.dir_x[k] = r[3]; rh8.ray.dir_y[k] = r[4]; rh8.ray.dir_z[k] = r[5];
              rh8.ray.tnear[k] = 0.0f; rh8.ray.tfar[k] = std::numeric_limits<float>::infinity();
              rh8.ray.mask[k] = 0xffffffffu; rh8.ray.flags[k] = 0; rh8.ray.time[k] = 0.0f;
              rh8.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            }
          }
          if (packet == 16) rtcIntersect16(valid, scene, &ctx, &rh16); else rtcIntersect8(valid, scene, &ctx, &rh8);
          for (int k = 0; k < packet && base + k < end; ++k) {
            unsigned g = packet == 16 ? rh16.hit.geomID[k] : rh8.hit.geomID[k];
            if (g != RTC_INVALID_GEOMETRY_ID) {
              out_t[base + k] = packet == 16 ? rh16.ray.tfar[k] : rh8.ray.tfar[k];
              out_p[base + k] = packet == 16 ? rh16.hit.primID[k] : rh8.hit.primID[k];
            }
          }
        }
      }
    }
  };
  auto t1 = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  double trace_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();

  FILE* f = std::fopen(argv[3], "wb");
  if (!f) { std::fprintf(stderr, "embree_raycast: cannot write %s\n", argv[3]); return 1; }
  size_t hits = 0;
  for (uint32_t i = 0; i < nr; ++i) {
    std::fwrite(&out_t[i], 4, 1, f);
    std::fwrite(&out_p[i], 4, 1, f);
    hits += out_p[i] != 0xffffffffu;
  }
  std::fclose(f);
  std::printf("{\"build_s\": %.4f, \"trace_s\": %.4f, \"mrays_per_s\": %.3f, \"hits\": %zu, \"triangles\": %u}\n", build_s, trace_s, nr / trace_s / 1e6, hits, nt);
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return 0;
}
