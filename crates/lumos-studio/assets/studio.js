'use strict';
/*
 * lumos studio: the browser side of `lumos serve` (docs/studio.md).
 *
 * The page holds two views of the open scene:
 *   - `desc`, the scene file's JSON, which the page edits, saves and sends back;
 *   - `model`, the server's preview model: the numbers the built scene really uses (camera
 *     frame, resolved colours, spot cosines, area lights as 64 points), with `desc_path`s
 *     saying where in `desc` each part came from.
 * An edit changes both at once, so that the WebGL2 preview follows the mouse at full frame rate,
 * then posts `desc` (debounced); the server's answer replaces `model`, since only the server
 * knows for sure what a description means.
 *
 * The preview computes per sample what `lumos render --integrator local` computes per camera
 * sample (crates/lumos-core/src/integrator/local.rs). The GLSL below is a port of the Rust
 * functions named in its comments; keep the two in step.
 *
 * No build step and no libraries: this file is embedded into the binary as it is.
 */
(function () {

// ============================================================================================
// Small helpers
// ============================================================================================

const vec = {
  add: (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]],
  sub: (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]],
  scale: (a, s) => [a[0] * s, a[1] * s, a[2] * s],
  dot: (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2],
  cross: (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]],
  length: (a) => Math.hypot(a[0], a[1], a[2]),
  normalize: (a) => vec.scale(a, 1 / vec.length(a)),
  finite: (a) => a.every(Number.isFinite),
  /** Rotation of `v` about the unit `axis` by `angle` radians (Rodrigues). */
  rotate(v, axis, angle) {
    const c = Math.cos(angle), s = Math.sin(angle);
    const k = vec.cross(axis, v), d = vec.dot(axis, v) * (1 - c);
    return [v[0] * c + k[0] * s + axis[0] * d, v[1] * c + k[1] * s + axis[1] * d, v[2] * c + k[2] * s + axis[2] * d];
  },
};

/** A colour value of the description or the model (a number is a grey) as [r, g, b]. */
function toRgb(v, fallback = [0, 0, 0]) {
  if (typeof v === 'number' && Number.isFinite(v)) return [v, v, v];
  if (Array.isArray(v) && v.length === 3 && v.every((x) => typeof x === 'number')) return v.slice();
  return fallback.slice();
}

/** True for the constant colours a slider may edit: a number or [r, g, b] (not a texture or spectrum). */
function isConstantColor(v) {
  return typeof v === 'number' || (Array.isArray(v) && v.length === 3 && v.every((x) => typeof x === 'number'));
}

/** Keeps edited numbers short in the saved JSON (7 significant digits, more than f32 holds). */
function tidy(x) {
  return Number.isFinite(x) ? Number(x.toPrecision(7)) : x;
}

/** A colour as the description writes it: one number for a grey, else a triple. */
function descColor(rgb) {
  const c = rgb.map(tidy);
  return c[0] === c[1] && c[1] === c[2] ? c[0] : c;
}

/** The exact sRGB encoding (crates/lumos-scene/src/image_io: encode_srgb). */
function srgbEncode(x) {
  return x < 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055;
}

function srgbDecode(x) {
  return x <= 0.04045 ? x / 12.92 : Math.pow((x + 0.055) / 1.055, 2.4);
}

/** A linear colour in [0, 1] as an `<input type=color>` value (sRGB-encoded hex). */
function rgbToHex(rgb) {
  return '#' + rgb.map((c) => Math.round(255 * srgbEncode(Math.min(Math.max(c, 0), 1))).toString(16).padStart(2, '0')).join('');
}

function hexToRgb(hex) {
  const n = parseInt(hex.slice(1), 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255].map((b) => srgbDecode(b / 255));
}

function clamp(x, lo, hi) {
  return Math.min(Math.max(x, lo), hi);
}

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

/** A promise with its resolve and reject functions outside. */
function deferred() {
  let resolve, reject;
  const promise = new Promise((res, rej) => { resolve = res; reject = rej; });
  return { promise, resolve, reject };
}

// --------------------------------------------------------------------------------------------
// desc_path: where a part of the model comes from in the description, e.g. `objects[2]`,
// `materials.red`, `objects[4].material`, `lights[0]` (the server's model::lookup).
// --------------------------------------------------------------------------------------------

/** The value at desc_path `path` in `root`, or null. A material name may contain dots or brackets, so a key of
 * `materials` is the whole rest of the path when that rest names an entry. */
function resolvePath(root, path) {
  if (typeof path !== 'string' || path === '') return null;
  let node = root, rest = path;
  while (rest.length > 0 && node !== null && typeof node === 'object') {
    if (rest[0] === '[') {
      const m = /^\[(\d+)\]/.exec(rest);
      if (!m) return null;
      node = node[Number(m[1])];
      rest = rest.slice(m[0].length);
      continue;
    }
    if (rest[0] === '.') rest = rest.slice(1);
    if (!Array.isArray(node) && Object.prototype.hasOwnProperty.call(node, rest)) return node[rest];
    const m = /^[^.[]+/.exec(rest);
    if (!m) return null;
    node = node[m[0]];
    rest = rest.slice(m[0].length);
  }
  return node === undefined ? null : node;
}

// ============================================================================================
// The server
// ============================================================================================

class ApiError extends Error {}

/** HTTP access with the page's token (docs/studio.md: header on fetches, query elsewhere). */
class Api {
  constructor(token) {
    this.token = token;
  }

  /** `path` with the token as a query parameter, for URLs that cannot carry headers. */
  url(path) {
    if (!this.token) return path;
    return path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(this.token);
  }

  async fetch(method, path, body, contentType) {
    const headers = {};
    if (this.token) headers['X-Lumos-Token'] = this.token;
    if (body !== undefined) headers['Content-Type'] = contentType || 'application/json';
    let response;
    try {
      response = await fetch(path, { method, headers, body, cache: 'no-store' });
    } catch (e) {
      throw new ApiError(`${method} ${path}: the server cannot be reached (${e.message})`);
    }
    if (!response.ok) {
      // Errors are {"error": message}; anything else is reported with its status.
      let message = `${method} ${path}: HTTP ${response.status}`;
      try {
        const j = await response.json();
        if (j && typeof j.error === 'string') message = j.error;
      } catch (_) { /* not JSON */ }
      throw new ApiError(message);
    }
    return response;
  }

  async json(method, path, value) {
    const r = await this.fetch(method, path, value === undefined ? undefined : JSON.stringify(value));
    const j = await r.json();
    if (j && typeof j.error === 'string') throw new ApiError(j.error);
    return j;
  }

  async binary(path) {
    return (await this.fetch('GET', path)).arrayBuffer();
  }
}

// --------------------------------------------------------------------------------------------
// Binary buffers (docs/studio.md): little-endian u32 and f32. Typed arrays read them directly
// on little-endian machines (every browser platform); the DataView path keeps others correct.
// --------------------------------------------------------------------------------------------

const LITTLE_ENDIAN = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

function readArray(Type, buffer, offset, count) {
  if (offset + count * 4 > buffer.byteLength) throw new Error('truncated buffer');
  if (LITTLE_ENDIAN) return new Type(buffer, offset, count);
  const dv = new DataView(buffer), out = new Type(count);
  const get = Type === Float32Array ? (o) => dv.getFloat32(o, true) : (o) => dv.getUint32(o, true);
  for (let i = 0; i < count; i++) out[i] = get(offset + 4 * i);
  return out;
}

/** GET /api/mesh/N: u32 n, m, flags (1 normals, 2 uvs); f32 positions, normals, uvs; u32 indices. */
function decodeMesh(buffer) {
  const dv = new DataView(buffer);
  const n = dv.getUint32(0, true), m = dv.getUint32(4, true), flags = dv.getUint32(8, true);
  let o = 12;
  const positions = readArray(Float32Array, buffer, o, 3 * n); o += 12 * n;
  let normals = null, uvs = null;
  if (flags & 1) { normals = readArray(Float32Array, buffer, o, 3 * n); o += 12 * n; }
  if (flags & 2) { uvs = readArray(Float32Array, buffer, o, 2 * n); o += 8 * n; }
  const indices = readArray(Uint32Array, buffer, o, 3 * m);
  for (let i = 0; i < indices.length; i++) if (indices[i] >= n) throw new Error(`mesh index ${indices[i]} out of range`);
  return { vertexCount: n, triangleCount: m, positions, normals, uvs, indices };
}

/** GET /api/texture/N: u32 width, height; f32 RGBA, bottom row first (v = 0 at the bottom). */
function decodeTexture(buffer) {
  const dv = new DataView(buffer);
  const width = dv.getUint32(0, true), height = dv.getUint32(4, true);
  return { width, height, texels: readArray(Float32Array, buffer, 8, 4 * width * height) };
}

// ============================================================================================
// Display: the camera's response, the exposure and the 8-bit view's display transform
// ============================================================================================

/** The display transforms of `film.tonemap`, in the order of Tonemap::ALL (uTonemap's values). */
const TONEMAPS = ['clamp', 'reinhard', 'aces', 'agx', 'pbr-neutral'];

// crates/lumos-scene/src/image_io/tonemap.rs, its constants and its matrices (as rows) as they
// are there. ACES: three.js's ACESFilmicToneMapping.
const ACES_INPUT = [[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]];
const ACES_OUTPUT = [[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]];
// AgX: three.js's AgXToneMapping.
const REC2020_TO_SRGB = [[1.6605, -0.5876, -0.0728], [-0.1246, 1.1329, -0.0083], [-0.0182, -0.1006, 1.1187]];
const AGX_INSET = [[0.856627153315983, 0.0951212405381588, 0.0482516061458583], [0.137318972929847, 0.761241990602591, 0.101439036467562], [0.11189821299995, 0.0767994186031903, 0.811302368396859]];
const AGX_OUTSET_INVERSE = [[0.899796955911611, 0.0871996192028351, 0.013003424885555], [0.11142098895748, 0.875575586156966, 0.0130034248855548], [0.11142098895748, 0.0871996192028349, 0.801379391839686]];
const AGX_MIN_EV = -12.47393, AGX_MAX_EV = 4.026069;
// Khronos PBR Neutral.
const PBR_F90 = 0.04, PBR_KS = 0.8 - PBR_F90, PBR_KD = 0.15;

/** m · v for a matrix of rows. */
function mat3Apply(m, v) {
  return m.map((r) => r[0] * v[0] + r[1] * v[1] + r[2] * v[2]);
}

/** The inverse of a matrix of rows (tonemap.rs `inverse`: cofactors over the determinant). */
function mat3Inverse(m) {
  const c = (r, k) => m[(r + 1) % 3][(k + 1) % 3] * m[(r + 2) % 3][(k + 2) % 3] - m[(r + 1) % 3][(k + 2) % 3] * m[(r + 2) % 3][(k + 1) % 3];
  const det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
  return [0, 1, 2].map((r) => [0, 1, 2].map((k) => c(k, r) / det));
}

// The inverses AgX applies (tonemap.rs agx_inverses): sRGB → Rec. 2020, and its outset matrix.
const SRGB_TO_REC2020 = mat3Inverse(REC2020_TO_SRGB);
const AGX_OUTSET = mat3Inverse(AGX_OUTSET_INVERSE);

/** tonemap.rs aces_fit: Stephen Hill's fit of the ACES RRT and ODT. */
function acesFit(v) {
  return (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081);
}

/** tonemap.rs agx_contrast: AgX's sigmoid, the 6th-order polynomial fit. */
function agxContrast(x) {
  const x2 = x * x, x4 = x2 * x2;
  return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

/** tonemap.rs agx_log: the log2 encoding normalised to [0, 1]. */
function agxLog(v) {
  return clamp((Math.log2(Math.max(v, 1e-10)) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV), 0, 1);
}

/** tonemap.rs pbr_neutral, of a non-negative colour. */
function pbrNeutral(c) {
  const x = Math.min(c[0], c[1], c[2]);
  const f = x <= 2 * PBR_F90 ? x - x * x / (4 * PBR_F90) : PBR_F90;
  const p = Math.max(c[0] - f, c[1] - f, c[2] - f);
  if (p <= PBR_KS) return c.map((v) => v - f);
  const pn = 1 - (1 - PBR_KS) * (1 - PBR_KS) / (p + 1 - 2 * PBR_KS);
  const g = 1 / (PBR_KD * (p - pn) + 1);
  return c.map((v) => (v - f) * pn / p * g + pn * (1 - g));
}

/** Tonemap::apply of transform `index` (TONEMAPS): the display-linear colour, each channel in
 * [0, 1], of a scene-linear colour with the exposure applied. NaN shows as 0. */
function tonemapColor(index, c) {
  c = c.map((v) => (Number.isNaN(v) ? 0 : clamp(v, -1e18, 1e18)));
  let out = c;
  if (index === 1) out = c.map((v) => Math.max(v, 0) / (1 + Math.max(v, 0)));
  else if (index === 2) out = mat3Apply(ACES_OUTPUT, mat3Apply(ACES_INPUT, c.map((v) => v / 0.6)).map(acesFit));
  else if (index === 3) {
    let v = mat3Apply(SRGB_TO_REC2020, c).map((x) => Math.max(x, 0));
    v = mat3Apply(AGX_INSET, v).map((x) => agxContrast(agxLog(x)));
    v = mat3Apply(AGX_OUTSET, v).map((x) => Math.pow(Math.max(x, 0), 2.2));
    out = mat3Apply(REC2020_TO_SRGB, v);
  } else if (index === 4) out = pbrNeutral(c.map((v) => Math.max(v, 0)));
  return out.map((v) => (Number.isNaN(v) ? 0 : clamp(v, 0, 1)));
}

/** The index in TONEMAPS of the model's film.tonemap (clamp when absent or unknown). */
function tonemapIndex(film) {
  return Math.max(0, TONEMAPS.indexOf(film && film.tonemap));
}

/** The model's film.response (the camera's exposure and white balance: film = M · linear RGB,
 * 9 numbers row-major) as rows; the identity when absent. */
function responseRows(film) {
  const m = film && film.response;
  if (!Array.isArray(m) || m.length !== 9 || !m.every(Number.isFinite)) return [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  return [m.slice(0, 3), m.slice(3, 6), m.slice(6, 9)];
}

/** A matrix of rows as uniformMatrix3fv takes it (untransposed): column-major. */
function columnMajor(rows) {
  return new Float32Array([0, 1, 2].flatMap((c) => rows.map((r) => r[c])));
}

/** A matrix of rows as a GLSL mat3 constructor, whose arguments are the columns. */
function glslMat3(rows) {
  const f = (x) => (/[.e]/.test(String(x)) ? String(x) : String(x) + '.0');
  return `mat3(${[0, 1, 2].map((c) => rows.map((r) => f(r[c])).join(', ')).join(',\n  ')})`;
}

// ============================================================================================
// GLSL
// ============================================================================================

/** Texture slots of a material (each has its own sampler: GLSL ES cannot index samplers). */
const TEX = { KA: 0, KD: 1, KS: 2, EMISSION: 3, BASE: 4, MR: 5, NORMAL: 6 };
const TEX_SLOTS = 7;
/** Texture units: 0 the light table, 1 the candela tables, 2.. the material's images. */
const LIGHT_UNIT = 0, CANDELA_UNIT = 1, IMAGE_UNIT0 = 2;
/** A photometric profile's candela table (docs/studio.md): CANDELA_W × CANDELA_H over (φ, θ). */
const CANDELA_W = 360, CANDELA_H = 180;
/** Texels per light record in the light table (see PreviewRenderer.uploadLights). */
const LIGHT_TEXELS = 5;
/** How much larger than its sphere or disc a proxy is, so that no covered sample is missed. */
const PROXY_MARGIN = 1.02;

const GLSL_HEADER = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp usampler2D;
`;

/**
 * From radiance to the 8-bit view's display-linear colour, as the server's PNG frames show it:
 * the camera's response (film.response: camera.exposure and film.white_balance, the matrix every
 * sample goes through in RGB mode), the view's exposure, then the display transform of
 * film.tonemap (crates/lumos-scene/src/image_io/tonemap.rs, Tonemap::apply), before the sRGB
 * encoding. The matrices are tonemap.rs's rows, turned into GLSL's column-major constructors.
 */
const GLSL_DISPLAY = `
uniform mat3 uResponse;   // film = uResponse · linear RGB (the identity by default)
uniform int uTonemap;     // film.tonemap: 0 clamp, 1 reinhard, 2 aces, 3 agx, 4 pbr-neutral

const mat3 ACES_INPUT = ${glslMat3(ACES_INPUT)};
const mat3 ACES_OUTPUT = ${glslMat3(ACES_OUTPUT)};
const mat3 SRGB_TO_REC2020 = ${glslMat3(SRGB_TO_REC2020)};
const mat3 REC2020_TO_SRGB = ${glslMat3(REC2020_TO_SRGB)};
const mat3 AGX_INSET = ${glslMat3(AGX_INSET)};
const mat3 AGX_OUTSET = ${glslMat3(AGX_OUTSET)};
const float AGX_MIN_EV = ${AGX_MIN_EV}, AGX_MAX_EV = ${AGX_MAX_EV};
const float PBR_F90 = ${PBR_F90}, PBR_KS = 0.8 - PBR_F90, PBR_KD = ${PBR_KD};

// aces_fit, agx_contrast, agx_log.
vec3 acesFit(vec3 v) {
  return (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081);
}
vec3 agxContrast(vec3 x) {
  vec3 x2 = x * x, x4 = x2 * x2;
  return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}
vec3 agxLog(vec3 v) {
  return clamp((log2(max(v, vec3(1e-10))) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV), 0.0, 1.0);
}

// pbr_neutral, of a non-negative colour.
vec3 pbrNeutral(vec3 c) {
  float x = min(c.r, min(c.g, c.b));
  float f = x <= 2.0 * PBR_F90 ? x - x * x / (4.0 * PBR_F90) : PBR_F90;
  float p = max(c.r - f, max(c.g - f, c.b - f));
  if (p <= PBR_KS) return c - f;
  float pn = 1.0 - (1.0 - PBR_KS) * (1.0 - PBR_KS) / (p + 1.0 - 2.0 * PBR_KS);
  float g = 1.0 / (PBR_KD * (p - pn) + 1.0);
  return (c - f) * pn / p * g + pn * (1.0 - g);
}

// NaN → 0 (comparisons with NaN are false); beyond ±1e18 as ±1e18.
float tonemapInput(float x) { return x > -1e18 ? min(x, 1e18) : (x <= -1e18 ? -1e18 : 0.0); }
// NaN → 0, then clamped to [0, 1].
vec3 unitRange(vec3 v) {
  return vec3(v.r > 0.0 ? min(v.r, 1.0) : 0.0, v.g > 0.0 ? min(v.g, 1.0) : 0.0, v.b > 0.0 ? min(v.b, 1.0) : 0.0);
}

// Tonemap::apply of the transforms other than clamp.
vec3 tonemap(vec3 c) {
  c = vec3(tonemapInput(c.r), tonemapInput(c.g), tonemapInput(c.b));
  vec3 o = c;
  if (uTonemap == 1) {
    c = max(c, 0.0);
    o = c / (1.0 + c);
  } else if (uTonemap == 2) {
    o = ACES_OUTPUT * acesFit(ACES_INPUT * (c / 0.6));
  } else if (uTonemap == 3) {
    vec3 v = max(SRGB_TO_REC2020 * c, 0.0);
    v = agxContrast(agxLog(AGX_INSET * v));
    v = pow(max(AGX_OUTSET * v, 0.0), vec3(2.2));
    o = REC2020_TO_SRGB * v;
  } else if (uTonemap == 4) {
    o = pbrNeutral(max(c, 0.0));
  }
  return unitRange(o);
}

// The display-linear colour in [0, 1] of radiance (exposureScale = 2^exposure). clamp is
// png_byte's: v·2^exposure, NaN → 0, clamped to [0, 1].
vec3 displayed(vec3 radiance, float exposureScale) {
  vec3 v = uResponse * radiance;
  v *= exposureScale;
  if (uTonemap != 0) return tonemap(v);
  v = vec3(v.r > 0.0 ? v.r : 0.0, v.g > 0.0 ? v.g : 0.0, v.b > 0.0 ? v.b : 0.0);
  return min(v, vec3(1.0));
}
`;

/** Camera uniforms and the projection, shared by every vertex and fragment shader. */
const GLSL_CAMERA = `
uniform mat4 uViewProj;
uniform vec3 uCamPos, uCamFwd, uCamRight, uCamUp;
uniform vec2 uHalf;        // half extents: perspective at distance 1, orthographic in scene units
uniform bool uOrtho;
uniform vec2 uTargetSize;  // the render target in samples (film pixels × k)
`;

/** The camera ray of a fragment, and its depth. */
const GLSL_CAMERA_FS = `
// camera.rs Camera::generate_ray. The target's sample (i, j), j from the bottom, lies at film
// ((i + 0.5)/W, 1 − (j + 0.5)/H): sx = 2x − 1 and sy = 1 − 2y are both 2·fragCoord/size − 1.
void cameraRay(out vec3 o, out vec3 d) {
  vec2 s = 2.0 * gl_FragCoord.xy / uTargetSize - 1.0;
  vec3 offset = uCamRight * (s.x * uHalf.x) + uCamUp * (s.y * uHalf.y);
  if (uOrtho) {
    o = uCamPos + offset;
    d = uCamFwd;
  } else {
    o = uCamPos;
    d = normalize(uCamFwd + offset);
  }
}

// The depth the rasterizer gives a triangle through p, for the ray-cast spheres and discs.
float depthOf(vec3 p) {
  vec4 c = uViewProj * vec4(p, 1.0);
  return clamp(0.5 * (c.z / c.w) + 0.5, 0.0, 1.0);
}
`;

/** Textures, materials, lights and the combined equation (and the display, for writeSample). */
const GLSL_SHADE = GLSL_DISPLAY + `
const float PI = 3.14159265358979;
const float INV_PI = 0.318309886183791;
const float BIG = 1.0e30;

uniform sampler2D uLights;      // light table, LIGHT_TEXELS texels per record
uniform sampler2D uCandela;     // the photometric profiles' candela tables, stacked (CANDELA_H rows each)
uniform int uNumPunctual;       // point, spot and directional records first
uniform int uNumAreaPoints;     // then the stand-in points of area lights
uniform vec3 uAmbient;          // I_A
uniform vec4 uTerms;            // emission, ambient, diffuse, specular: 1 shown, 0 hidden
uniform bool uEncodeSamples;    // no float targets: store sRGB-encoded samples in [0, 1] (displayed())
uniform float uExposureScale;   // 2^exposure (for uEncodeSamples)
uniform uint uObjectId;         // object index + 1, 0 for none (the pick buffer)

// MODEL (a #define of each program): 0 none (emission only), 1 phong, 2 pbr. One program
// per model keeps each shader small, which matters on software GL.
uniform bool uNormalized, uTwoSided, uHasEmission, uHasMR, uHasNormalMap;
uniform float uShininess, uMetallic, uRoughness, uTransmission, uIor;
uniform vec3 uCondEta, uCondK;   // a rough conductor's complex index η + ik, per channel
uniform float uCondAlpha;        // and its GGX α
uniform int uTexKind[${TEX_SLOTS}];      // 0 black, 1 constant, 2 checker, 3 image
uniform vec3 uTexA[${TEX_SLOTS}];        // constant colour, or the checker's even colour
uniform vec3 uTexB[${TEX_SLOTS}];        // the checker's odd colour
uniform vec2 uTexScale[${TEX_SLOTS}];
uniform ivec2 uTexMode[${TEX_SLOTS}];    // wrap (0 repeat, 1 clamp), filter (0 bilinear, 1 nearest)
uniform sampler2D uImg0, uImg1, uImg2, uImg3, uImg4, uImg5, uImg6;

layout(location = 0) out vec4 oColor;
layout(location = 1) out uint oId;

// ---- textures (texture.rs, texture/image.rs) ----

// image.rs bounded(): NaN to 0, far beyond any image size clamped.
float bounded(float x) {
  return isnan(x) ? 0.0 : clamp(x, -1.0e9, 1.0e9);
}

// ImageTexture::wrap_index. GLSL's % is undefined for negative operands, hence the mirror.
int wrapIndex(int i, int n, int mode) {
  if (mode == 1) return clamp(i, 0, n - 1);
  return i >= 0 ? i % n : (n - 1) - ((-i - 1) % n);
}

vec3 texel(sampler2D img, int i, int j) {
  return texelFetch(img, ivec2(i, j), 0).rgb;
}

// ImageTexture::eval: texel i covers [i, i + 1), its centre at i + 0.5; row 0 is v = 0.
vec3 imageEval(sampler2D img, vec2 uv, vec2 scale, ivec2 mode) {
  ivec2 size = textureSize(img, 0);
  float x = bounded(uv.x * scale.x * float(size.x));
  float y = bounded(uv.y * scale.y * float(size.y));
  if (mode.y == 1) {
    return texel(img, wrapIndex(int(floor(x)), size.x, mode.x), wrapIndex(int(floor(y)), size.y, mode.x));
  }
  x -= 0.5;
  y -= 0.5;
  float x0 = floor(x), y0 = floor(y);
  float fx = x - x0, fy = y - y0;
  int i0 = wrapIndex(int(x0), size.x, mode.x), i1 = wrapIndex(int(x0) + 1, size.x, mode.x);
  int j0 = wrapIndex(int(y0), size.y, mode.x), j1 = wrapIndex(int(y0) + 1, size.y, mode.x);
  vec3 bottom = texel(img, i0, j0) * (1.0 - fx) + texel(img, i1, j0) * fx;
  vec3 top = texel(img, i0, j1) * (1.0 - fx) + texel(img, i1, j1) * fx;
  return bottom * (1.0 - fy) + top * fy;
}

// Texture::eval.
vec3 texEval(int i, sampler2D img, vec2 uv) {
  int kind = uTexKind[i];
  if (kind == 1) return uTexA[i];
  if (kind == 2) {
    int n = int(floor(bounded(uv.x * uTexScale[i].x))) + int(floor(bounded(uv.y * uTexScale[i].y)));
    return (n & 1) == 0 ? uTexA[i] : uTexB[i];
  }
  if (kind == 3) return imageEval(img, uv, uTexScale[i], uTexMode[i]);
  return vec3(0.0);
}

// ---- shading frame (math/frame.rs Frame::from_normal) ----

void frameFromNormal(vec3 n, out vec3 s, out vec3 t) {
  float sgn = n.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (sgn + n.z);
  float b = n.x * n.y * a;
  s = vec3(1.0 + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
  t = vec3(b, sgn + n.y * n.y * a, -n.y);
}

// ---- Phong (bsdf/phong.rs Phong::eval_terms): f·cos θi in the local frame ----

void phongTerms(vec3 wo, vec3 wi, vec3 kd, vec3 ks, out vec3 dif, out vec3 spec) {
  dif = vec3(0.0);
  spec = vec3(0.0);
  float cosI = wi.z;
  if (cosI <= 0.0 || wo.z <= 0.0) return;
  dif = kd * (INV_PI * cosI);
  // R = reflection of L about N; in the local frame that negates x and y.
  float vDotR = wo.x * -wi.x + wo.y * -wi.y + wo.z * wi.z;
  if (vDotR > 0.0) {
    float lobe = pow(vDotR, uShininess);
    spec = uNormalized ? ks * ((uShininess + 2.0) * 0.5 * INV_PI * lobe * cosI) : ks * (INV_PI * lobe);
  }
}

// ---- pbr (bsdf/pbr.rs, microfacet.rs Ggx, fresnel.rs) ----

struct PbrPoint { vec3 base; float metallic; float transmission; float alpha; float eta; };

// Pbr::at.
PbrPoint pbrAt(vec2 uv, bool entering) {
  float metallic = uMetallic, roughness = uRoughness;
  if (uHasMR) {
    vec3 mr = texEval(${TEX.MR}, uImg${TEX.MR}, uv);
    roughness *= mr.g;
    metallic *= mr.b;
  }
  float r = clamp(roughness, 0.0, 1.0);
  return PbrPoint(texEval(${TEX.BASE}, uImg${TEX.BASE}, uv), clamp(metallic, 0.0, 1.0), uTransmission,
                  max(r * r, 1.0e-3), entering ? uIor : 1.0 / uIor);
}

float ggxD(float alpha, vec3 h) {
  if (h.z <= 0.0) return 0.0;
  float a2 = alpha * alpha;
  float t = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
  return 1.0 / (PI * a2 * t * t);
}

float ggxLambda(float alpha, vec3 w) {
  float z2 = w.z * w.z;
  if (z2 == 0.0) return BIG;
  float a2tan2 = alpha * alpha * (w.x * w.x + w.y * w.y) / z2;
  return 0.5 * (sqrt(1.0 + a2tan2) - 1.0);
}

float ggxG2(float alpha, vec3 wo, vec3 wi) {
  return 1.0 / (1.0 + ggxLambda(alpha, wo) + ggxLambda(alpha, wi));
}

// ---- rough conductors (bsdf/conductor.rs): exact Fresnel of η + ik, GGX ----

vec2 cmul(vec2 a, vec2 b) { return vec2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x); }
vec2 cdiv(vec2 a, vec2 b) {
  float d = b.x * b.x + b.y * b.y;
  return vec2((a.x * b.x + a.y * b.y) / d, (a.y * b.x - a.x * b.y) / d);
}
float cnorm(vec2 a) { return a.x * a.x + a.y * a.y; }
vec2 csqrt(vec2 z) {
  float m = sqrt(cnorm(z));
  float re = sqrt(max(0.5 * (m + z.x), 0.0)), im = sqrt(max(0.5 * (m - z.x), 0.0));
  return vec2(re, z.y < 0.0 ? -im : im);
}

// fresnel_conductor: unpolarised reflectance at cos θi.
float fresnelConductor(float cosI, float eta, float k) {
  cosI = clamp(cosI, 0.0, 1.0);
  vec2 n = vec2(eta, k);
  float sin2I = 1.0 - cosI * cosI;
  vec2 sin2T = cdiv(vec2(sin2I, 0.0), cmul(n, n));
  vec2 cosT = csqrt(vec2(1.0, 0.0) - sin2T);
  vec2 ci = vec2(cosI, 0.0);
  vec2 rParl = cdiv(cmul(n, ci) - cosT, cmul(n, ci) + cosT);
  vec2 rPerp = cdiv(ci - cmul(n, cosT), ci + cmul(n, cosT));
  return 0.5 * (cnorm(rParl) + cnorm(rPerp));
}

// Conductor::eval: F(wo·h)·D·G2/(4 cos θo), all of it specular.
void conductorTerms(vec3 wo, vec3 wi, out vec3 dif, out vec3 spec) {
  dif = vec3(0.0);
  spec = vec3(0.0);
  if (wo.z <= 0.0 || wi.z <= 0.0) return;
  vec3 h = wo + wi;
  float len = length(h);
  if (!(len > 0.0)) return;
  h /= len;
  float c = dot(wo, h);
  vec3 f = vec3(fresnelConductor(c, uCondEta.r, uCondK.r), fresnelConductor(c, uCondEta.g, uCondK.g), fresnelConductor(c, uCondEta.b, uCondK.b));
  spec = f * (ggxD(uCondAlpha, h) * ggxG2(uCondAlpha, wo, wi) / (4.0 * wo.z));
}

vec3 schlick(vec3 f0, float cosTheta) {
  float w = clamp(1.0 - cosTheta, 0.0, 1.0);
  float w2 = w * w;
  return f0 + (vec3(1.0) - f0) * (w2 * w2 * w);
}

float fresnelDielectric(float cosI, float eta) {
  cosI = clamp(cosI, 0.0, 1.0);
  float sin2T = (1.0 - cosI * cosI) / (eta * eta);
  if (sin2T >= 1.0) return 1.0;
  float cosT = sqrt(1.0 - sin2T);
  float rs = (cosI - eta * cosT) / (cosI + eta * cosT);
  float rp = (eta * cosI - cosT) / (eta * cosI + cosT);
  return 0.5 * (rs * rs + rp * rp);
}

// PbrPoint::eval_terms: the Lambert part as diffuse, GGX reflection and the glass lobe as specular.
void pbrTerms(PbrPoint m, vec3 wo, vec3 wi, out vec3 dif, out vec3 spec) {
  dif = vec3(0.0);
  spec = vec3(0.0);
  if (wo.z <= 0.0 || wi.z == 0.0) return;
  float opaque = (1.0 - m.metallic) * (1.0 - m.transmission);
  float glass = (1.0 - m.metallic) * m.transmission;
  if (wi.z > 0.0) {
    dif = m.base * (opaque * INV_PI * wi.z);
    vec3 hs = wo + wi;
    float hl = length(hs);
    if (!(hl > 0.0)) return;
    vec3 h = hs / hl;
    float cosOH = dot(wo, h);
    vec3 fresnel = schlick(m.base, cosOH) * m.metallic + schlick(vec3(0.04), cosOH) * opaque;
    if (glass > 0.0) fresnel += vec3(glass * fresnelDielectric(cosOH, m.eta));
    spec = fresnel * (ggxD(m.alpha, h) * ggxG2(m.alpha, wo, wi) / (4.0 * wo.z));
    return;
  }
  if (glass <= 0.0) return;
  // refraction_half_vector.
  vec3 hs = wi * m.eta + wo;
  if (dot(hs, hs) <= 0.0) return;
  vec3 h = normalize(hs);
  if (h.z < 0.0) h = -h;
  float cosOH = dot(wo, h), cosIH = dot(wi, h);
  if (!(cosOH > 0.0 && cosIH < 0.0)) return;
  float transmitted = 1.0 - fresnelDielectric(cosOH, m.eta);
  float denom = (cosIH + cosOH / m.eta) * (cosIH + cosOH / m.eta);
  float ft = ggxD(m.alpha, h) * ggxG2(m.alpha, wo, wi) * transmitted * (-cosIH) * cosOH / (denom * wo.z * m.eta * m.eta);
  spec = m.base * (glass * ft);
}

// ---- punctual lights (light/punctual.rs) ----

float smoothstepR(float e0, float e1, float x) {
  if (e1 <= e0) return x >= e0 ? 1.0 : 0.0;
  float t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Spot::factor for the unit direction w leaving the light.
float spotFactor(vec3 axis, float cosCutoff, float cosFalloff, float exponent, vec3 w) {
  float cosA = dot(axis, w);
  if (cosA < cosCutoff) return 0.0;
  float edge = smoothstepR(cosCutoff, cosFalloff, cosA);
  return exponent == 0.0 ? edge : edge * pow(max(cosA, 0.0), exponent);
}

float rangeWindow(float d, float range) {
  float x = d / range;
  float x2 = x * x;
  float w = clamp(1.0 - x2 * x2, 0.0, 1.0);
  return w * w;
}

vec4 lightTexel(int column, int row) {
  return texelFetch(uLights, ivec2(column, row), 0);
}

// Candela of profile \`slot\` toward unit w leaving the light: its table bilinear, repeating in
// φ = atan2(w.z, w.x) ∈ [0, 2π), clamped in θ = acos(w.y); texel centres at (i + ½)/W, (j + ½)/H.
float candelaAt(int slot, vec3 w) {
  float theta = acos(clamp(w.y, -1.0, 1.0));
  float phi = atan(w.z, w.x);
  if (phi < 0.0) phi += 2.0 * PI;
  float x = phi / (2.0 * PI) * ${CANDELA_W}.0 - 0.5, y = theta / PI * ${CANDELA_H}.0 - 0.5;
  float fx0 = floor(x), fy0 = floor(y);
  float fx = x - fx0, fy = y - fy0;
  int x0 = int(fx0), y0 = int(fy0);
  int xa = (x0 % ${CANDELA_W} + ${CANDELA_W}) % ${CANDELA_W}, xb = (xa + 1) % ${CANDELA_W};
  int base = slot * ${CANDELA_H};
  int ya = base + clamp(y0, 0, ${CANDELA_H - 1}), yb = base + clamp(y0 + 1, 0, ${CANDELA_H - 1});
  float c00 = texelFetch(uCandela, ivec2(xa, ya), 0).r, c10 = texelFetch(uCandela, ivec2(xb, ya), 0).r;
  float c01 = texelFetch(uCandela, ivec2(xa, yb), 0).r, c11 = texelFetch(uCandela, ivec2(xb, yb), 0).r;
  return mix(mix(c00, c10, fx), mix(c01, c11, fx), fy);
}

// ---- the combined equation (integrator/local.rs, direct.rs) ----

struct Surface {
  vec3 p;    // the hit point
  vec3 ng;   // true normal (its orientation matters: emission, pbr's inside)
  vec3 ns;   // shading normal, unit, either side
  vec2 uv;
  vec3 dpdu, dpdv;  // ∂p/∂u, ∂p/∂v (the tangent frame of normal maps; zero where undefined)
};

// bsdf/normal_map.rs perturb: the texel c read as the tangent-space normal 2c − 1 in the frame
// (t, b, ns), t = ∂p/∂u made orthogonal to ns (or Frame::from_normal's s), b = ns × t turned
// to ∂p/∂v's side.
vec3 mappedNormal(Surface sf, vec3 c) {
  vec3 m = 2.0 * c - 1.0;
  vec3 n = sf.ns;
  if (m.x == 0.0 && m.y == 0.0 && m.z > 0.0) return n;
  vec3 t = sf.dpdu - n * dot(n, sf.dpdu);
  float len = length(t);
  if (len > 1e-12 * length(sf.dpdu) && len > 0.0 && !isinf(len)) {
    t /= len;
  } else {
    vec3 s0, t0;
    frameFromNormal(n, s0, t0);
    t = s0;
  }
  vec3 b = cross(n, t);
  if (dot(sf.dpdv, b) < 0.0) b = -b;
  vec3 mapped = t * m.x + b * m.y + n * m.z;
  float l = length(mapped);
  return l > 0.0 && !isinf(l) ? mapped / l : n;
}

struct Material { vec3 kd; vec3 ks; PbrPoint pbr; };

void localTerms(Material mat, vec3 wo, vec3 wi, out vec3 dif, out vec3 spec) {
  if (MODEL == 1) phongTerms(wo, wi, mat.kd, mat.ks, dif, spec);
  else if (MODEL == 3) conductorTerms(wo, wi, dif, spec);
  else pbrTerms(mat.pbr, wo, wi, dif, spec);
}

vec3 shade(Surface sf, vec3 d) {
  vec3 wo = -d;
  // Material::shading_normal (the normal map's, if any), then ShadingPoint::new: turned to face
  // the viewer.
  vec3 ns = uHasNormalMap ? mappedNormal(sf, texEval(${TEX.NORMAL}, uImg${TEX.NORMAL}, sf.uv)) : sf.ns;
  vec3 n = dot(ns, wo) < 0.0 ? -ns : ns;
  bool entering = dot(wo, sf.ng) > 0.0;
  vec3 emission = vec3(0.0), ambient = vec3(0.0), diffuse = vec3(0.0), specular = vec3(0.0);
  // Material::emitted.
  if (uHasEmission && (uTwoSided || dot(sf.ng, wo) > 0.0)) emission = texEval(${TEX.EMISSION}, uImg${TEX.EMISSION}, sf.uv);
  if (MODEL != 0) {
    Material mat;
    mat.kd = vec3(0.0);
    mat.ks = vec3(0.0);
    mat.pbr = PbrPoint(vec3(0.0), 0.0, 0.0, 1.0, 1.0);
    if (MODEL == 1) {
      ambient = texEval(${TEX.KA}, uImg${TEX.KA}, sf.uv) * uAmbient;
      mat.kd = texEval(${TEX.KD}, uImg${TEX.KD}, sf.uv);
      mat.ks = texEval(${TEX.KS}, uImg${TEX.KS}, sf.uv);
    } else if (MODEL == 2) {
      mat.pbr = pbrAt(sf.uv, entering);
      // Pbr::ambient: the diffuse colour c·(1 − m)·(1 − t) (at(uv, true) differs only in η).
      ambient = mat.pbr.base * ((1.0 - mat.pbr.metallic) * (1.0 - mat.pbr.transmission)) * uAmbient;
    }
    vec3 fs, ft;
    frameFromNormal(n, fs, ft);
    vec3 woL = vec3(dot(wo, fs), dot(wo, ft), dot(wo, n));
    vec3 dif, spec;
    // Punctual lights deliver π·I (direct_lighting: intensity * PI).
    for (int i = 0; i < uNumPunctual; ++i) {
      vec4 t0 = lightTexel(0, i), t1 = lightTexel(1, i);
      vec3 wi, weight;
      if (t0.w < 0.5) {
        // Point::arriving / intensity_at.
        vec3 to = t0.xyz - sf.p;
        float dist = length(to);
        if (!(dist > 0.0)) continue;
        wi = to / dist;
        vec4 t2 = lightTexel(2, i);
        float angular = 1.0;
        vec4 t4 = lightTexel(4, i);
        if (t2.w > 0.5) {
          vec4 t3 = lightTexel(3, i);
          angular = spotFactor(t3.xyz, t3.w, t4.x, t4.y, -wi);
        }
        // Point::angular: × the profile's candela (t4.z: its slot + 1, 0 for none).
        if (t4.z > 0.5) angular *= candelaAt(int(t4.z) - 1, -wi);
        float window = t1.w > 0.0 ? rangeWindow(dist, t1.w) : 1.0;
        float polynomial = t2.x + t2.y * dist + t2.z * dist * dist;
        weight = t1.rgb * (angular * window / polynomial) * PI;
      } else {
        wi = t0.xyz;
        weight = t1.rgb * PI;
      }
      vec3 wiL = vec3(dot(wi, fs), dot(wi, ft), dot(wi, n));
      localTerms(mat, woL, wiL, dif, spec);
      diffuse += dif * weight;
      specular += spec * weight;
    }
    // Area lights: each stand-in point carries radiance × area / 64 (AreaLight::sample's
    // radiance / pdf with pdf = d² / (A·|cos θl|)), emitting to its normal's side unless two-sided.
    for (int i = 0; i < uNumAreaPoints; ++i) {
      int row = uNumPunctual + i;
      vec4 a0 = lightTexel(0, row), a1 = lightTexel(1, row), a2 = lightTexel(2, row);
      vec3 to = a0.xyz - sf.p;
      float d2 = dot(to, to);
      if (!(d2 > 0.0)) continue;
      float dist = sqrt(d2);
      float cosL = dot(a1.xyz, to) / dist;
      if (!(a0.w > 0.5 || cosL < 0.0) || cosL == 0.0) continue;
      vec3 wi = to / dist;
      vec3 weight = a2.rgb * (abs(cosL) / d2);
      vec3 wiL = vec3(dot(wi, fs), dot(wi, ft), dot(wi, n));
      localTerms(mat, woL, wiL, dif, spec);
      diffuse += dif * weight;
      specular += spec * weight;
    }
  }
  return emission * uTerms.x + ambient * uTerms.y + diffuse * uTerms.z + specular * uTerms.w;
}

vec3 srgbEncode(vec3 x) {
  return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, greaterThanEqual(x, vec3(0.0031308)));
}

void writeSample(vec3 radiance) {
  if (uEncodeSamples) {
    // Each sample through the response, the exposure and the display transform, encoded.
    oColor = vec4(srgbEncode(displayed(radiance, uExposureScale)), 1.0);
  } else {
    oColor = vec4(radiance, 1.0);
  }
  oId = uObjectId;
}
`;

// ---- triangles: meshes and quads ----

const MESH_VS = GLSL_HEADER + GLSL_CAMERA + `
in vec3 aPos;
in vec3 aNormal;
in vec3 aFaceNormal;
in vec2 aUv;
in vec3 aDpdu;
in vec3 aDpdv;
out vec3 vPos;
out vec3 vNormal;
flat out vec3 vFaceNormal;
out vec2 vUv;
flat out vec3 vDpdu;
flat out vec3 vDpdv;
void main() {
  vPos = aPos;
  vNormal = aNormal;
  vFaceNormal = aFaceNormal;
  vUv = aUv;
  vDpdu = aDpdu;
  vDpdv = aDpdv;
  gl_Position = uViewProj * vec4(aPos, 1.0);
}
`;

const MESH_FS = GLSL_HEADER + GLSL_CAMERA + GLSL_CAMERA_FS + GLSL_SHADE + `
uniform bool uHasNormals;
in vec3 vPos;
in vec3 vNormal;
flat in vec3 vFaceNormal;
in vec2 vUv;
flat in vec3 vDpdu;
flat in vec3 vDpdv;
void main() {
  vec3 o, d;
  cameraRay(o, d);
  // TriangleMesh::geometry: interpolated normals when the mesh has them, the true normal
  // turned to their side; otherwise the face normal. uv: the mesh's, or (b1, b2).
  vec3 ng = vFaceNormal, ns = vFaceNormal;
  if (uHasNormals) {
    float len = length(vNormal);
    if (len > 0.0) {
      ns = vNormal / len;
      ng = dot(ng, vNormal) < 0.0 ? -ng : ng;
    }
  }
  writeSample(shade(Surface(vPos, ng, ns, vUv, vDpdu, vDpdv), d));
}
`;

// ---- spheres: a bounding cube, ray cast in the fragment shader ----

const SPHERE_VS = GLSL_HEADER + GLSL_CAMERA + `
in vec3 aPos;             // unit cube corner
uniform vec3 uCenter;
uniform float uRadius;
void main() {
  gl_Position = uViewProj * vec4(uCenter + aPos * (uRadius * ${PROXY_MARGIN.toFixed(2)}), 1.0);
}
`;

const SPHERE_FS = GLSL_HEADER + GLSL_CAMERA + GLSL_CAMERA_FS + GLSL_SHADE + `
uniform vec3 uCenter;
uniform float uRadius;
const float GAMMA8 = 8.0 * 5.9604645e-8 / (1.0 - 8.0 * 5.9604645e-8);
void main() {
  vec3 o, d;
  cameraRay(o, d);
  // shape/sphere.rs Sphere::intersect.
  vec3 f = o - uCenter;
  float a = dot(d, d);
  float b = -dot(f, d);
  float r2 = uRadius * uRadius;
  float invA = 1.0 / a;
  vec3 l = f + d * (b * invA);
  float disc = r2 - dot(l, l);
  if (disc < 0.0) discard;
  float f2 = dot(f, f);
  float q = b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(a * disc);
  float t0 = 0.0, t1 = 0.0;
  if (q != 0.0) {
    t0 = q * invA;
    t1 = (f2 - r2) / q;
  }
  if (t0 > t1) { float s = t0; t0 = t1; t1 = s; }
  float eps = GAMMA8 * (sqrt(f2) + uRadius) * sqrt(invA);
  float t;
  if (t0 > eps) t = t0;
  else if (t1 > eps) t = t1;
  else discard;
  // Sphere::geometry_at: the point reprojected onto the sphere, u = φ/2π, v = θ/π.
  vec3 local = o + d * t - uCenter;
  float len = length(local);
  local = len > 0.0 ? local * (uRadius / len) : vec3(0.0, uRadius, 0.0);
  vec3 n = local / uRadius;
  vec3 p = uCenter + local;
  float phi = atan(n.z, n.x);
  if (phi < 0.0) phi += 2.0 * PI;
  float theta = acos(clamp(n.y, -1.0, 1.0));
  // ∂p/∂φ = (−z, 0, x), ∂p/∂θ = (y cos φ, −ρ, y sin φ), ρ = √(x² + z²), scaled by 2π and π.
  float rho = sqrt(local.x * local.x + local.z * local.z);
  vec3 dpdu = vec3(0.0), dpdv = vec3(0.0);
  if (rho > 0.0) {
    dpdu = vec3(-local.z, 0.0, local.x) * (2.0 * PI);
    dpdv = vec3(local.y * local.x / rho, -rho, local.y * local.z / rho) * PI;
  }
  gl_FragDepth = depthOf(p);
  writeSample(shade(Surface(p, n, n, vec2(phi / (2.0 * PI), theta / PI), dpdu, dpdv), d));
}
`;

// ---- discs: a square in the disc's plane, ray cast ----

const DISC_VS = GLSL_HEADER + GLSL_CAMERA + `
in vec3 aPos;             // unit square corner (x, y in ±1)
uniform vec3 uCenter, uDiscS, uDiscT;
uniform float uRadius;
void main() {
  vec3 p = uCenter + (uDiscS * aPos.x + uDiscT * aPos.y) * (uRadius * ${PROXY_MARGIN.toFixed(2)});
  gl_Position = uViewProj * vec4(p, 1.0);
}
`;

const DISC_FS = GLSL_HEADER + GLSL_CAMERA + GLSL_CAMERA_FS + GLSL_SHADE + `
uniform vec3 uCenter, uDiscN, uDiscS, uDiscT;
uniform float uRadius;
void main() {
  vec3 o, d;
  cameraRay(o, d);
  // shape/disc.rs Disc::intersect.
  float denom = dot(uDiscN, d);
  if (denom == 0.0) discard;
  float t = dot(uDiscN, uCenter - o) / denom;
  if (!(t > 0.0)) discard;
  vec3 hit = o + d * t;
  if (dot(hit - uCenter, hit - uCenter) > uRadius * uRadius) discard;
  // Disc::geometry_at: polar uv (r / R, φ / 2π) in the disc's frame.
  vec3 q = hit - uCenter;
  q -= uDiscN * dot(q, uDiscN);
  vec3 p = uCenter + q;
  float phi = atan(dot(q, uDiscT), dot(q, uDiscS));
  if (phi < 0.0) phi += 2.0 * PI;
  vec2 uv = vec2(min(length(q) / uRadius, 1.0), phi / (2.0 * PI));
  // ∂p/∂u = R·q/|q|, ∂p/∂v = 2π·(n × q).
  float r = length(q);
  vec3 dpdu = r > 0.0 ? q * (uRadius / r) : vec3(0.0);
  vec3 dpdv = cross(uDiscN, q) * (2.0 * PI);
  gl_FragDepth = depthOf(p);
  writeSample(shade(Surface(p, uDiscN, uDiscN, uv, dpdu, dpdv), d));
}
`;

// ---- resolve: k × k samples → one 8-bit sRGB pixel (crates/lumos-scene image_io png_byte) ----

const FULLSCREEN_VS = `#version 300 es
void main() {
  // One triangle covering the viewport.
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
`;

const RESOLVE_FS = GLSL_HEADER + GLSL_DISPLAY + `
uniform sampler2D uColor;
uniform usampler2D uIds;
uniform int uK;
uniform float uExposureScale;
uniform bool uDecodeSamples;   // the samples are sRGB-encoded (no float targets)
uniform uint uSelected;        // object index + 1 to outline, 0 for none
uniform int uOutline;          // outline half-width in pixels (0: none)
out vec4 oColor;

vec3 srgbEncode(vec3 x) {
  return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, greaterThanEqual(x, vec3(0.0031308)));
}
vec3 srgbDecode(vec3 x) {
  return mix(x / 12.92, pow((x + 0.055) / 1.055, vec3(2.4)), greaterThan(x, vec3(0.04045)));
}

uint idAt(ivec2 pixel) {
  ivec2 size = textureSize(uIds, 0) / uK;
  pixel = clamp(pixel, ivec2(0), size - 1);
  return texelFetch(uIds, pixel * uK + uK / 2, 0).r;
}

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec3 sum = vec3(0.0);
  for (int j = 0; j < uK; ++j)
    for (int i = 0; i < uK; ++i) {
      vec3 s = texelFetch(uColor, px * uK + ivec2(i, j), 0).rgb;
      sum += uDecodeSamples ? srgbDecode(s) : s;
    }
  vec3 v = sum / float(uK * uK);
  vec3 encoded;
  if (uDecodeSamples) {
    encoded = srgbEncode(v);
  } else {
    // png_byte: the response, v·2^exposure, the display transform (clamp: NaN → 0, clamp to
    // [0, 1]), sRGB, round.
    encoded = srgbEncode(displayed(v, uExposureScale));
  }
  encoded = floor(encoded * 255.0 + 0.5) / 255.0;
  if (uSelected != 0u && uOutline > 0) {
    // The selection's outline: pixels where it meets anything else.
    bool inside = idAt(px) == uSelected;
    bool edge = false;
    for (int k = 1; k <= uOutline; ++k) {
      edge = edge || ((idAt(px + ivec2(k, 0)) == uSelected) != inside) || ((idAt(px - ivec2(k, 0)) == uSelected) != inside)
                  || ((idAt(px + ivec2(0, k)) == uSelected) != inside) || ((idAt(px - ivec2(0, k)) == uSelected) != inside);
    }
    if (edge) encoded = vec3(1.0, 0.62, 0.1);
  }
  oColor = vec4(encoded, 1.0);
}
`;

// ============================================================================================
// WebGL2 plumbing
// ============================================================================================

function compileProgram(gl, vsSource, fsSource, name) {
  const compile = (type, source) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS) && !gl.isContextLost()) {
      const log = gl.getShaderInfoLog(s);
      gl.deleteShader(s);
      throw new Error(`${name} ${type === gl.VERTEX_SHADER ? 'vertex' : 'fragment'} shader: ${log}`);
    }
    return s;
  };
  const program = gl.createProgram();
  const vs = compile(gl.VERTEX_SHADER, vsSource), fs = compile(gl.FRAGMENT_SHADER, fsSource);
  gl.attachShader(program, vs);
  gl.attachShader(program, fs);
  // Fixed attribute locations, so that one vertex array layout serves every program.
  ['aPos', 'aNormal', 'aFaceNormal', 'aUv', 'aDpdu', 'aDpdv'].forEach((a, i) => gl.bindAttribLocation(program, i, a));
  gl.linkProgram(program);
  gl.deleteShader(vs);
  gl.deleteShader(fs);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS) && !gl.isContextLost()) {
    throw new Error(`${name} program: ${gl.getProgramInfoLog(program)}`);
  }
  // Uniform locations by name ("uTexKind" for an array's first element).
  const uniforms = {};
  const count = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < count; i++) {
    const info = gl.getActiveUniform(program, i);
    const base = info.name.replace(/\[0\]$/, '');
    uniforms[base] = gl.getUniformLocation(program, info.name);
  }
  return { program, uniforms, name };
}

/** Sets uniform `name` of `prog` if the program uses it (the compiler drops unused ones). */
function setUniform(gl, prog, name, type, ...values) {
  const loc = prog.uniforms[name];
  if (loc === undefined || loc === null) return;
  gl['uniform' + type](loc, ...values);
}

/**
 * A supersampled render target: linear radiance (RGBA32F, or RGBA16F, or sRGB-encoded RGBA8
 * without float colour buffers), object ids (R32UI) for picking and the outline, and depth.
 */
class SampleTarget {
  constructor(gl, format, width, height, k) {
    this.gl = gl;
    this.width = width;
    this.height = height;
    this.k = k;
    this.samplesW = width * k;
    this.samplesH = height * k;
    const W = this.samplesW, H = this.samplesH;
    const texture = (internal, fmt, type) => {
      const t = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, t);
      gl.texStorage2D(gl.TEXTURE_2D, 1, internal, W, H);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
      return t;
    };
    this.color = texture(format.internal, format.format, format.type);
    this.ids = texture(gl.R32UI, gl.RED_INTEGER, gl.UNSIGNED_INT);
    this.depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, this.depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT32F, W, H);
    this.fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, this.color, 0);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT1, gl.TEXTURE_2D, this.ids, 0);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, this.depth);
    gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.COLOR_ATTACHMENT1]);
    this.complete = gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  dispose() {
    const gl = this.gl;
    gl.deleteFramebuffer(this.fbo);
    gl.deleteTexture(this.color);
    gl.deleteTexture(this.ids);
    gl.deleteRenderbuffer(this.depth);
  }
}

/** An 8-bit colour target for offscreen resolves (previewPixels). */
class ByteTarget {
  constructor(gl, width, height) {
    this.gl = gl;
    this.width = width;
    this.height = height;
    this.texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, width, height);
    this.fbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, this.texture, 0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  dispose() {
    this.gl.deleteFramebuffer(this.fbo);
    this.gl.deleteTexture(this.texture);
  }
}

// ============================================================================================
// Camera geometry (camera.rs)
// ============================================================================================

/** CameraFrame::look_at; null when position and look_at coincide or up is parallel to the view. */
function lookAtFrame(position, lookAt, up) {
  const forward = vec.normalize(vec.sub(lookAt, position));
  const r = vec.cross(forward, up);
  const len = vec.length(r);
  if (!vec.finite(forward) || !(len > 1e-6 * vec.length(up))) return null;
  const right = vec.scale(r, 1 / len);
  return { forward, right, up: vec.cross(right, forward) };
}

/** The ray of camera.rs generate_ray through film point (fx, fy) in [0,1]², y down. */
function cameraRay(cam, fx, fy) {
  const sx = 2 * fx - 1, sy = 1 - 2 * fy;
  const offset = vec.add(vec.scale(cam.right, sx * cam.half_width), vec.scale(cam.up, sy * cam.half_height));
  if (cam.type === 'orthographic') return { o: vec.add(cam.position, offset), d: cam.forward };
  return { o: cam.position, d: vec.normalize(vec.add(cam.forward, offset)) };
}

/** Film coordinates ([0,1]², y down) of world point p, or null behind the camera. */
function projectToFilm(cam, p) {
  const v = vec.sub(p, cam.position);
  const z = vec.dot(v, cam.forward);
  let sx, sy;
  if (cam.type === 'orthographic') {
    sx = vec.dot(v, cam.right) / cam.half_width;
    sy = vec.dot(v, cam.up) / cam.half_height;
    if (z < 0) return null;
  } else {
    if (!(z > 0)) return null;
    sx = vec.dot(v, cam.right) / (z * cam.half_width);
    sy = vec.dot(v, cam.up) / (z * cam.half_height);
  }
  return [(sx + 1) / 2, (1 - sy) / 2];
}

/**
 * The view-projection matrix (column-major) whose clip x, y are the film's sx, sy exactly:
 * x_clip = (p − e)·right / half_width (× z for perspective), so that a triangle covers the
 * samples whose generate_ray rays hit it.
 */
function viewProjection(cam, near, far) {
  const e = cam.position, r = cam.right, u = cam.up, f = cam.forward;
  const hw = cam.half_width, hh = cam.half_height;
  const rows = [];
  rows.push([r[0] / hw, r[1] / hw, r[2] / hw, -vec.dot(r, e) / hw]);
  rows.push([u[0] / hh, u[1] / hh, u[2] / hh, -vec.dot(u, e) / hh]);
  const fe = -vec.dot(f, e);
  if (cam.type === 'orthographic') {
    const a = 2 / (far - near), b = -(far + near) / (far - near);
    rows.push([f[0] * a, f[1] * a, f[2] * a, fe * a + b]);
    rows.push([0, 0, 0, 1]);
  } else {
    const a = (far + near) / (far - near), b = -2 * far * near / (far - near);
    rows.push([f[0] * a, f[1] * a, f[2] * a, fe * a + b]);
    rows.push([f[0], f[1], f[2], fe]);
  }
  const m = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let row = 0; row < 4; row++) m[c * 4 + row] = rows[row][c];
  return m;
}

// ============================================================================================
// The preview renderer
// ============================================================================================

/** Triangle vertex layout: position, shading normal, face normal, uv, ∂p/∂u, ∂p/∂v (17 floats). */
const VERTEX_FLOATS = 17;

/** Sample budget of one supersampled target (RGBA32F + R32UI + depth: 24 bytes a sample). */
const MAX_TARGET_SAMPLES = 16 * 1024 * 1024;

class PreviewRenderer {
  constructor(canvas) {
    const gl = canvas.getContext('webgl2', { antialias: false, depth: false, stencil: false, alpha: false, premultipliedAlpha: false, preserveDrawingBuffer: false });
    if (!gl) throw new Error('this browser has no WebGL2: the preview cannot be drawn');
    this.gl = gl;
    this.canvas = canvas;
    this.maxSize = Math.min(gl.getParameter(gl.MAX_TEXTURE_SIZE), gl.getParameter(gl.MAX_RENDERBUFFER_SIZE));
    // Float colour buffers keep the samples linear and unclamped until the resolve, as the
    // film does; without them the samples are stored sRGB-encoded (exact except at edges of
    // over-exposed areas, where the film averages before clamping).
    const float = gl.getExtension('EXT_color_buffer_float');
    this.formats = [];
    if (float) {
      this.formats.push({ internal: gl.RGBA32F, format: gl.RGBA, type: gl.FLOAT, encoded: false, name: 'RGBA32F' });
      this.formats.push({ internal: gl.RGBA16F, format: gl.RGBA, type: gl.HALF_FLOAT, encoded: false, name: 'RGBA16F' });
    }
    this.formats.push({ internal: gl.RGBA8, format: gl.RGBA, type: gl.UNSIGNED_BYTE, encoded: true, name: 'RGBA8 (sRGB samples)' });
    this.format = null;

    // Programs by shape kind and material model, compiled on first use.
    this.programs = new Map();
    for (const kind of ['mesh', 'sphere', 'disc']) for (const model of [0, 1, 2]) this.program(kind, model);
    this.resolveProgram = compileProgram(gl, FULLSCREEN_VS, RESOLVE_FS, 'resolve');
    gl.useProgram(this.resolveProgram.program);
    setUniform(gl, this.resolveProgram, 'uColor', '1i', 0);
    setUniform(gl, this.resolveProgram, 'uIds', '1i', 1);

    // A black 1×1 float texture stands in for every unused sampler.
    this.dummyTexture = this.floatTexture(1, 1, new Float32Array(4));
    this.emptyVao = gl.createVertexArray();
    this.cube = this.proxyVao(PreviewRenderer.cubeVertices());
    this.square = this.proxyVao(new Float32Array([-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, -1, 0, 1, 1, 0, -1, 1, 0]));
    this.meshes = [];      // {vao, buffer, count, hasNormals, bounds}
    this.images = [];      // GL textures of the model's images
    this.quads = null;     // one buffer of every quad's two triangles
    this.lightTexture = null;
    this.lightCounts = { punctual: 0, area: 0 };
    this.materials = [];   // uniform packs
    this.model = null;
    this.canvasTarget = null;
    this.warnings = [];
  }

  /** The program drawing shapes of `kind` (mesh, sphere, disc) with material `model`. */
  program(kind, model) {
    const key = kind + model;
    let prog = this.programs.get(key);
    if (!prog) {
      const gl = this.gl;
      const [vs, fs] = { mesh: [MESH_VS, MESH_FS], sphere: [SPHERE_VS, SPHERE_FS], disc: [DISC_VS, DISC_FS] }[kind];
      prog = compileProgram(gl, vs, fs.replace('\n', `\n#define MODEL ${model}\n`), `${kind} (model ${model})`);
      gl.useProgram(prog.program);
      setUniform(gl, prog, 'uLights', '1i', LIGHT_UNIT);
      setUniform(gl, prog, 'uCandela', '1i', CANDELA_UNIT);
      for (let s = 0; s < TEX_SLOTS; s++) setUniform(gl, prog, 'uImg' + s, '1i', IMAGE_UNIT0 + s);
      this.programs.set(key, prog);
    }
    return prog;
  }

  static cubeVertices() {
    // 12 triangles, counter-clockwise seen from outside.
    const c = [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]];
    const faces = [[3, 2, 1, 0], [6, 7, 4, 5], [7, 3, 0, 4], [2, 6, 5, 1], [7, 6, 2, 3], [0, 1, 5, 4]];
    const out = [];
    for (const [a, b, cc, d] of faces) for (const i of [a, b, cc, a, cc, d]) out.push(...c[i]);
    return new Float32Array(out);
  }

  proxyVao(positions) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, positions, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    return { vao, buffer, count: positions.length / 3 };
  }

  floatTexture(width, height, data) {
    const gl = this.gl;
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    // NEAREST: the shaders fetch texels and filter exactly as image.rs does.
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, width, height, 0, gl.RGBA, gl.FLOAT, data);
    return t;
  }

  /** Replaces the scene: the geometry buffers, the images, then the model's uniforms. */
  setScene(model, meshes, textures) {
    const gl = this.gl;
    for (const m of this.meshes) { gl.deleteVertexArray(m.vao); gl.deleteBuffer(m.buffer); }
    for (const t of this.images) gl.deleteTexture(t);
    this.meshes = meshes.map((m) => this.uploadMesh(m));
    this.textureData = textures;  // kept: the candela tables are stacked from them (uploadLights)
    this.images = textures.map((t) => {
      if (t.width > this.maxSize || t.height > this.maxSize) this.warnings.push(`texture ${t.width}×${t.height} exceeds this GPU's ${this.maxSize}`);
      return this.floatTexture(t.width, t.height, t.texels);
    });
    this.setModel(model);
  }

  /** De-indexes a mesh into one vertex per triangle corner: the face normal is then a plain
   * attribute (the true normal decides emission's side), and so are the barycentric uvs
   * (b1, b2) that a mesh without uvs uses (TriangleMesh::geometry). */
  uploadMesh(mesh) {
    const gl = this.gl;
    const { positions: P, normals: N, uvs: T, indices: I } = mesh;
    const data = new Float32Array(I.length * VERTEX_FLOATS);
    const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < P.length; i += 3) {
      for (let a = 0; a < 3; a++) { min[a] = Math.min(min[a], P[i + a]); max[a] = Math.max(max[a], P[i + a]); }
    }
    const BARY = [[0, 0], [1, 0], [0, 1]];
    for (let t = 0; t < I.length; t += 3) {
      const i0 = 3 * I[t], i1 = 3 * I[t + 1], i2 = 3 * I[t + 2];
      const e1 = [P[i1] - P[i0], P[i1 + 1] - P[i0 + 1], P[i1 + 2] - P[i0 + 2]];
      const e2 = [P[i2] - P[i0], P[i2 + 1] - P[i0 + 1], P[i2 + 2] - P[i0 + 2]];
      let fn = vec.cross(e1, e2);
      const len = vec.length(fn);
      fn = len > 0 ? vec.scale(fn, 1 / len) : [0, 0, 1];
      // ∂p/∂u, ∂p/∂v (triangle.rs uv_derivatives; without uvs, u = b1 and v = b2).
      let dpdu = e1, dpdv = e2;
      if (T) {
        const [a, b, c] = [I[t], I[t + 1], I[t + 2]];
        const d02 = [T[2 * a] - T[2 * c], T[2 * a + 1] - T[2 * c + 1]], d12 = [T[2 * b] - T[2 * c], T[2 * b + 1] - T[2 * c + 1]];
        const dp02 = [P[i0] - P[i2], P[i0 + 1] - P[i2 + 1], P[i0 + 2] - P[i2 + 2]];
        const dp12 = [P[i1] - P[i2], P[i1 + 1] - P[i2 + 1], P[i1 + 2] - P[i2 + 2]];
        const det = d02[0] * d12[1] - d02[1] * d12[0];
        const inv = 1 / det;
        if (det === 0 || !Number.isFinite(inv)) { dpdu = [0, 0, 0]; dpdv = [0, 0, 0]; }
        else {
          dpdu = vec.scale(vec.sub(vec.scale(dp02, d12[1]), vec.scale(dp12, d02[1])), inv);
          dpdv = vec.scale(vec.sub(vec.scale(dp12, d02[0]), vec.scale(dp02, d12[0])), inv);
        }
      }
      for (let c = 0; c < 3; c++) {
        const v = I[t + c], o = (t + c) * VERTEX_FLOATS;
        data[o] = P[3 * v]; data[o + 1] = P[3 * v + 1]; data[o + 2] = P[3 * v + 2];
        if (N) { data[o + 3] = N[3 * v]; data[o + 4] = N[3 * v + 1]; data[o + 5] = N[3 * v + 2]; }
        else { data[o + 3] = fn[0]; data[o + 4] = fn[1]; data[o + 5] = fn[2]; }
        data[o + 6] = fn[0]; data[o + 7] = fn[1]; data[o + 8] = fn[2];
        if (T) { data[o + 9] = T[2 * v]; data[o + 10] = T[2 * v + 1]; }
        else { data[o + 9] = BARY[c][0]; data[o + 10] = BARY[c][1]; }
        data.set(dpdu, o + 11);
        data.set(dpdv, o + 14);
      }
    }
    const { vao, buffer } = this.triangleVao(data);
    return { vao, buffer, count: I.length, hasNormals: !!N, triangles: I.length / 3, bounds: [min, max] };
  }

  triangleVao(data) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    const stride = VERTEX_FLOATS * 4;
    [[0, 3, 0], [1, 3, 3], [2, 3, 6], [3, 2, 9], [4, 3, 11], [5, 3, 14]].forEach(([loc, size, offset]) => {
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, gl.FLOAT, false, stride, offset * 4);
    });
    gl.bindVertexArray(null);
    return { vao, buffer };
  }

  /** A local edit changed `what` of the model: 'camera' or 'film' (read at each frame),
   * 'lights', 'materials', or anything else (everything but meshes and images). */
  update(model, what) {
    this.model = model;
    if (what === 'lights') this.uploadLights();
    else if (what === 'materials') this.materials = model.materials.map((m) => this.materialPack(m));
    else if (what !== 'camera' && what !== 'film') this.setModel(model);
  }

  /** The model changed (materials, lights, camera, quads…) but not the meshes or images. */
  setModel(model) {
    this.model = model;
    this.uploadQuads();
    this.uploadLights();
    this.materials = model.materials.map((m) => this.materialPack(m));
  }

  /** Every quad as two triangles (o, o+u, o+u+v), (o, o+u+v, o+v) with uv (s, t); the
   * normal is normalize(edge_u × edge_v) on both. */
  uploadQuads() {
    const gl = this.gl;
    if (this.quads) { gl.deleteVertexArray(this.quads.vao); gl.deleteBuffer(this.quads.buffer); this.quads = null; }
    const quads = this.model.objects.filter((o) => o.kind === 'quad');
    this.quadFirst = new Map();
    if (quads.length === 0) return;
    const data = new Float32Array(quads.length * 6 * VERTEX_FLOATS);
    let o = 0;
    this.model.objects.forEach((q, index) => {
      if (q.kind !== 'quad') return;
      this.quadFirst.set(index, o / VERTEX_FLOATS);
      const n = q.normal || vec.normalize(vec.cross(q.edge_u, q.edge_v));
      const p00 = q.origin, p10 = vec.add(q.origin, q.edge_u), p01 = vec.add(q.origin, q.edge_v), p11 = vec.add(p10, q.edge_v);
      for (const [p, uv] of [[p00, [0, 0]], [p10, [1, 0]], [p11, [1, 1]], [p00, [0, 0]], [p11, [1, 1]], [p01, [0, 1]]]) {
        data.set([...p, ...n, ...n, ...uv, ...q.edge_u, ...q.edge_v], o);
        o += VERTEX_FLOATS;
      }
    });
    this.quads = this.triangleVao(data);
  }

  /**
   * The light table: one row per record, LIGHT_TEXELS RGBA32F texels each.
   *   point / directional: [position or to_light, type] [intensity, range (0: none)]
   *                        [kc, kl, kq, spot?] [axis, cos_cutoff] [cos_falloff_start, exponent,
   *                        candela slot + 1 (0: no profile)]
   *   area point:          [position, two_sided] [normal] [radiance × area / 64]
   */
  uploadLights() {
    const gl = this.gl;
    const punctual = [], area = [], profiles = [];
    for (const l of this.model.lights) {
      if (l.type === 'point') {
        const s = l.spot;
        const att = l.attenuation || [0, 0, 1];
        const table = l.profile && this.textureData && this.textureData[l.profile.image];
        if (table) profiles.push(table);
        punctual.push([...l.position, 0, ...toRgb(l.intensity), l.range > 0 ? l.range : 0, ...att, s ? 1 : 0,
          ...(s ? s.axis : [0, 0, 0]), s ? s.cos_cutoff : 0, s ? s.cos_falloff_start : 0, s ? s.exponent : 0, table ? profiles.length : 0, 0]);
      } else if (l.type === 'directional') {
        punctual.push([...l.to_light, 1, ...toRgb(l.intensity), 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
      } else if (l.type === 'area') {
        for (const p of l.points || []) {
          area.push([...p.position, p.two_sided ? 1 : 0, ...p.normal, 0, ...toRgb(p.radiance_area), 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        }
      }
    }
    const rows = punctual.concat(area);
    const height = Math.max(1, Math.min(rows.length, this.maxSize));
    if (rows.length > this.maxSize) this.warnings.push(`${rows.length} light records: only ${this.maxSize} are previewed`);
    const data = new Float32Array(height * LIGHT_TEXELS * 4);
    rows.slice(0, height).forEach((r, i) => data.set(r, i * LIGHT_TEXELS * 4));
    if (this.lightTexture) gl.deleteTexture(this.lightTexture);
    this.lightTexture = this.floatTexture(LIGHT_TEXELS, height, data);
    // The candela tables, stacked in one texture (a shader cannot index an array of samplers).
    const rowsPerTable = CANDELA_H, texels = CANDELA_W * CANDELA_H * 4;
    const stacked = new Float32Array(Math.max(1, profiles.length) * texels);
    profiles.forEach((t, i) => {
      if (t.width === CANDELA_W && t.height === CANDELA_H) stacked.set(t.texels.subarray(0, texels), i * texels);
      else this.warnings.push(`a candela table of ${t.width}×${t.height} texels, not ${CANDELA_W}×${CANDELA_H}`);
    });
    if (this.candelaTexture) gl.deleteTexture(this.candelaTexture);
    this.candelaTexture = this.floatTexture(CANDELA_W, Math.max(1, profiles.length) * rowsPerTable, stacked);
    this.lightCounts = { punctual: Math.min(punctual.length, height), area: Math.max(0, Math.min(area.length, height - punctual.length)) };
  }

  /** A material's uniforms, computed once per model. */
  materialPack(m) {
    const pack = {
      model: m.model === 'phong' ? 1 : m.model === 'pbr' ? 2 : m.model === 'conductor' ? 3 : 0,
      condEta: toRgb(m.eta, [1, 1, 1]), condK: toRgb(m.k), condAlpha: m.alpha ?? 1,
      kind: new Int32Array(TEX_SLOTS), a: new Float32Array(3 * TEX_SLOTS), b: new Float32Array(3 * TEX_SLOTS),
      scale: new Float32Array(2 * TEX_SLOTS), mode: new Int32Array(2 * TEX_SLOTS), images: new Array(TEX_SLOTS).fill(-1),
      normalized: !!m.normalized, twoSided: !!m.two_sided, hasEmission: !!m.emission, hasMR: !!m.metallic_roughness, hasNormalMap: !!m.normal_map,
      shininess: m.shininess ?? 1, metallic: m.metallic ?? 0, roughness: m.roughness ?? 0.5, transmission: m.transmission ?? 0, ior: m.ior ?? 1.5,
    };
    const put = (slot, t) => {
      if (!t) return;
      if (t.constant !== undefined) {
        pack.kind[slot] = 1;
        pack.a.set(toRgb(t.constant), 3 * slot);
      } else if (t.checker) {
        pack.kind[slot] = 2;
        pack.a.set(toRgb(t.checker.even), 3 * slot);
        pack.b.set(toRgb(t.checker.odd), 3 * slot);
        const s = t.checker.scale;
        pack.scale.set(typeof s === 'number' ? [s, s] : (s || [2, 2]), 2 * slot);
      } else if (t.image !== undefined) {
        pack.kind[slot] = 3;
        const s = t.scale;
        pack.scale.set(typeof s === 'number' ? [s, s] : (s || [1, 1]), 2 * slot);
        pack.mode.set([t.wrap === 'clamp' ? 1 : 0, t.filter === 'nearest' ? 1 : 0], 2 * slot);
        pack.images[slot] = t.image;
      }
    };
    put(TEX.KA, m.ka);
    put(TEX.KD, m.kd);
    put(TEX.KS, m.ks);
    put(TEX.EMISSION, m.emission);
    put(TEX.BASE, m.base_color);
    put(TEX.MR, m.metallic_roughness);
    put(TEX.NORMAL, m.normal_map);
    return pack;
  }

  /** World bounds of everything drawn (proxies included), for the depth range. */
  sceneBoxes() {
    const boxes = [];
    const m = PROXY_MARGIN;
    for (const o of this.model.objects) {
      if (o.kind === 'sphere') {
        const r = o.radius * m * Math.sqrt(3);
        boxes.push([vec.sub(o.center, [r, r, r]), vec.add(o.center, [r, r, r])]);
      } else if (o.kind === 'disc') {
        const r = o.radius * m * Math.SQRT2;
        boxes.push([vec.sub(o.center, [r, r, r]), vec.add(o.center, [r, r, r])]);
      } else if (o.kind === 'quad') {
        const pts = [o.origin, vec.add(o.origin, o.edge_u), vec.add(o.origin, o.edge_v), vec.add(vec.add(o.origin, o.edge_u), o.edge_v)];
        boxes.push([[0, 1, 2].map((a) => Math.min(...pts.map((p) => p[a]))), [0, 1, 2].map((a) => Math.max(...pts.map((p) => p[a])))]);
      } else if (o.kind === 'mesh' && this.meshes[o.mesh]) {
        boxes.push(this.meshes[o.mesh].bounds);
      }
    }
    return boxes.filter((b) => vec.finite(b[0]) && vec.finite(b[1]));
  }

  /** Near and far planes around the scene. Near is as far out as no visible point is cut:
   * a point at distance r lies at least r·cos θ_corner along the view axis. */
  depthRange(cam) {
    const boxes = this.sceneBoxes();
    let far = 0, nearest = Infinity;
    for (const [lo, hi] of boxes) {
      for (let c = 0; c < 8; c++) {
        const p = [c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]];
        far = Math.max(far, vec.dot(vec.sub(p, cam.position), cam.forward));
      }
      // Distance from the eye to the box.
      const q = [0, 1, 2].map((a) => clamp(cam.position[a], lo[a], hi[a]));
      nearest = Math.min(nearest, vec.length(vec.sub(q, cam.position)));
    }
    far = far > 0 ? far * 1.01 + 1e-3 : 1;
    if (cam.type === 'orthographic') return [-1e-3 * far, far];
    const cosCorner = 1 / Math.sqrt(1 + cam.half_width ** 2 + cam.half_height ** 2);
    const near = Math.max(Number.isFinite(nearest) ? 0.98 * nearest * cosCorner : 0, 1e-5 * far);
    return [Math.min(near, 0.5 * far), far];
  }

  /** The first sample format this GPU can render to. */
  chooseFormat() {
    if (this.format) return this.format;
    const gl = this.gl;
    for (const f of this.formats) {
      const t = new SampleTarget(gl, f, 4, 4, 1);
      const ok = t.complete;
      t.dispose();
      if (ok) { this.format = f; return f; }
    }
    throw new Error('no usable render target format');
  }

  /** The largest supersampling ≤ k that fits the GPU's limits and the memory budget. */
  fitK(width, height, k) {
    while (k > 1 && (width * k > this.maxSize || height * k > this.maxSize || width * height * k * k > MAX_TARGET_SAMPLES)) k--;
    return k;
  }

  target(width, height, k) {
    const format = this.chooseFormat();
    k = this.fitK(width, height, k);
    return new SampleTarget(this.gl, format, width, height, k);
  }

  /** Draws the model's objects into `target` (one sample per target pixel). */
  drawSamples(target, view) {
    const gl = this.gl, model = this.model, cam = model.camera;
    gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
    gl.viewport(0, 0, target.samplesW, target.samplesH);
    gl.disable(gl.BLEND);
    gl.disable(gl.CULL_FACE);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.depthMask(true);
    const exposureScale = Math.pow(2, model.film.exposure || 0);
    const response = responseRows(model.film), tonemap = tonemapIndex(model.film);
    // Escaped rays show the background; local.rs counts it with the emission term.
    const bg = toRgb(model.background).map((c) => c * view.terms[0]);
    if (this.format.encoded) {
      // As writeSample stores a sample: the response, the exposure, the display transform.
      const shown = tonemapColor(tonemap, mat3Apply(response, bg).map((c) => c * exposureScale));
      gl.clearBufferfv(gl.COLOR, 0, [...shown.map(srgbEncode), 1]);
    } else {
      gl.clearBufferfv(gl.COLOR, 0, [...bg, 1]);
    }
    gl.clearBufferuiv(gl.COLOR, 1, [0, 0, 0, 0]);
    gl.clearBufferfv(gl.DEPTH, 0, [1]);

    const [near, far] = this.depthRange(cam);
    const viewProj = viewProjection(cam, near, far);
    gl.activeTexture(gl.TEXTURE0 + LIGHT_UNIT);
    gl.bindTexture(gl.TEXTURE_2D, this.lightTexture);
    gl.activeTexture(gl.TEXTURE0 + CANDELA_UNIT);
    gl.bindTexture(gl.TEXTURE_2D, this.candelaTexture);

    const common = (prog) => {
      gl.useProgram(prog.program);
      gl.uniformMatrix4fv(prog.uniforms.uViewProj, false, viewProj);
      setUniform(gl, prog, 'uCamPos', '3fv', cam.position);
      setUniform(gl, prog, 'uCamFwd', '3fv', cam.forward);
      setUniform(gl, prog, 'uCamRight', '3fv', cam.right);
      setUniform(gl, prog, 'uCamUp', '3fv', cam.up);
      setUniform(gl, prog, 'uHalf', '2f', cam.half_width, cam.half_height);
      setUniform(gl, prog, 'uOrtho', '1i', cam.type === 'orthographic' ? 1 : 0);
      setUniform(gl, prog, 'uTargetSize', '2f', target.samplesW, target.samplesH);
      setUniform(gl, prog, 'uNumPunctual', '1i', this.lightCounts.punctual);
      setUniform(gl, prog, 'uNumAreaPoints', '1i', this.lightCounts.area);
      setUniform(gl, prog, 'uAmbient', '3fv', toRgb(model.ambient));
      setUniform(gl, prog, 'uTerms', '4fv', view.terms);
      setUniform(gl, prog, 'uEncodeSamples', '1i', this.format.encoded ? 1 : 0);
      setUniform(gl, prog, 'uExposureScale', '1f', exposureScale);
      setUniform(gl, prog, 'uResponse', 'Matrix3fv', false, columnMajor(response));
      setUniform(gl, prog, 'uTonemap', '1i', tonemap);
    };

    // Objects grouped by program: (kind, material model).
    const groups = new Map();
    model.objects.forEach((o, i) => {
      const kind = o.kind === 'quad' ? 'mesh' : o.kind;
      const pack = this.materials[o.material];
      if (!pack || !(kind === 'mesh' || kind === 'sphere' || kind === 'disc')) return;
      const key = kind + pack.model;
      if (!groups.has(key)) groups.set(key, { kind, model: pack.model, objects: [] });
      groups.get(key).objects.push(i);
    });

    for (const { kind, model: materialModel, objects } of groups.values()) {
      const prog = this.program(kind, materialModel);
      common(prog);
      if (kind === 'sphere') {
        gl.bindVertexArray(this.cube.vao);
        // Only the cube's far faces: one fragment per covered sample even with the eye inside it.
        gl.enable(gl.CULL_FACE);
        gl.frontFace(gl.CCW);
        gl.cullFace(gl.FRONT);
      } else if (kind === 'disc') {
        gl.bindVertexArray(this.square.vao);
      }
      for (const i of objects) {
        const o = model.objects[i];
        this.bindMaterial(prog, o, i);
        if (o.kind === 'quad') {
          if (!this.quads) continue;
          setUniform(gl, prog, 'uHasNormals', '1i', 0);
          gl.bindVertexArray(this.quads.vao);
          gl.drawArrays(gl.TRIANGLES, this.quadFirst.get(i), 6);
        } else if (o.kind === 'mesh') {
          const mesh = this.meshes[o.mesh];
          if (!mesh) continue;
          setUniform(gl, prog, 'uHasNormals', '1i', mesh.hasNormals ? 1 : 0);
          gl.bindVertexArray(mesh.vao);
          gl.drawArrays(gl.TRIANGLES, 0, mesh.count);
        } else if (o.kind === 'sphere') {
          setUniform(gl, prog, 'uCenter', '3fv', o.center);
          setUniform(gl, prog, 'uRadius', '1f', o.radius);
          gl.drawArrays(gl.TRIANGLES, 0, this.cube.count);
        } else {
          let s = o.tangent, t = o.bitangent;
          if (!s || !t) {
            // Frame::from_normal, when the model leaves the frame out.
            const n = o.normal, sgn = n[2] >= 0 ? 1 : -1, a = -1 / (sgn + n[2]), b = n[0] * n[1] * a;
            s = [1 + sgn * n[0] * n[0] * a, sgn * b, -sgn * n[0]];
            t = [b, sgn + n[1] * n[1] * a, -n[1]];
          }
          setUniform(gl, prog, 'uCenter', '3fv', o.center);
          setUniform(gl, prog, 'uRadius', '1f', o.radius);
          setUniform(gl, prog, 'uDiscN', '3fv', o.normal);
          setUniform(gl, prog, 'uDiscS', '3fv', s);
          setUniform(gl, prog, 'uDiscT', '3fv', t);
          gl.drawArrays(gl.TRIANGLES, 0, this.square.count);
        }
      }
      gl.disable(gl.CULL_FACE);
    }
    gl.bindVertexArray(null);
  }

  /** Sets the uniforms of object `index`'s material. */
  bindMaterial(prog, object, index) {
    const gl = this.gl;
    const pack = this.materials[object.material];
    setUniform(gl, prog, 'uObjectId', '1ui', index + 1);
    setUniform(gl, prog, 'uNormalized', '1i', pack.normalized ? 1 : 0);
    setUniform(gl, prog, 'uTwoSided', '1i', pack.twoSided ? 1 : 0);
    setUniform(gl, prog, 'uHasEmission', '1i', pack.hasEmission ? 1 : 0);
    setUniform(gl, prog, 'uHasMR', '1i', pack.hasMR ? 1 : 0);
    setUniform(gl, prog, 'uHasNormalMap', '1i', pack.hasNormalMap ? 1 : 0);
    setUniform(gl, prog, 'uShininess', '1f', pack.shininess);
    setUniform(gl, prog, 'uMetallic', '1f', pack.metallic);
    setUniform(gl, prog, 'uRoughness', '1f', pack.roughness);
    setUniform(gl, prog, 'uTransmission', '1f', pack.transmission);
    setUniform(gl, prog, 'uIor', '1f', pack.ior);
    setUniform(gl, prog, 'uCondEta', '3fv', pack.condEta);
    setUniform(gl, prog, 'uCondK', '3fv', pack.condK);
    setUniform(gl, prog, 'uCondAlpha', '1f', pack.condAlpha);
    setUniform(gl, prog, 'uTexKind', '1iv', pack.kind);
    setUniform(gl, prog, 'uTexA', '3fv', pack.a);
    setUniform(gl, prog, 'uTexB', '3fv', pack.b);
    setUniform(gl, prog, 'uTexScale', '2fv', pack.scale);
    setUniform(gl, prog, 'uTexMode', '2iv', pack.mode);
    for (let s = 0; s < TEX_SLOTS; s++) {
      gl.activeTexture(gl.TEXTURE0 + IMAGE_UNIT0 + s);
      gl.bindTexture(gl.TEXTURE_2D, this.images[pack.images[s]] || this.dummyTexture);
    }
  }

  /** Averages target's k × k samples into the bound framebuffer (canvas or byte target). */
  resolve(target, view, width, height) {
    const gl = this.gl, prog = this.resolveProgram;
    gl.viewport(0, 0, width, height);
    gl.disable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    gl.useProgram(prog.program);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, target.color);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, target.ids);
    setUniform(gl, prog, 'uK', '1i', target.k);
    setUniform(gl, prog, 'uExposureScale', '1f', Math.pow(2, this.model.film.exposure || 0));
    setUniform(gl, prog, 'uResponse', 'Matrix3fv', false, columnMajor(responseRows(this.model.film)));
    setUniform(gl, prog, 'uTonemap', '1i', tonemapIndex(this.model.film));
    setUniform(gl, prog, 'uDecodeSamples', '1i', this.format.encoded ? 1 : 0);
    setUniform(gl, prog, 'uSelected', '1ui', view.selected >= 0 ? view.selected + 1 : 0);
    setUniform(gl, prog, 'uOutline', '1i', view.outline || 0);
    gl.bindVertexArray(this.emptyVao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
  }

  /** Draws the preview on the canvas at its current pixel size with k × k samples per pixel. */
  drawCanvas(view, k) {
    const gl = this.gl, w = this.canvas.width, h = this.canvas.height;
    if (!this.model || w === 0 || h === 0) return;
    k = this.fitK(w, h, k);
    const t = this.canvasTarget;
    if (!t || t.width !== w || t.height !== h || t.k !== k) {
      if (t) t.dispose();
      this.canvasTarget = this.target(w, h, k);
    }
    this.drawSamples(this.canvasTarget, view);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    this.resolve(this.canvasTarget, view, w, h);
  }

  /** The preview at width × height, 8-bit sRGB RGBA, top row first, with no outline. */
  renderPixels(width, height, k, view) {
    const gl = this.gl;
    const target = this.target(width, height, k);
    const out = new ByteTarget(gl, width, height);
    try {
      this.drawSamples(target, Object.assign({}, view, { selected: -1, outline: 0 }));
      gl.bindFramebuffer(gl.FRAMEBUFFER, out.fbo);
      this.resolve(target, { selected: -1, outline: 0 }, width, height);
      const bottomUp = new Uint8Array(width * height * 4);
      gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, bottomUp);
      const data = new Uint8Array(width * height * 4);
      const row = width * 4;
      for (let y = 0; y < height; y++) data.set(bottomUp.subarray((height - 1 - y) * row, (height - y) * row), y * row);
      return { width, height, data, k: target.k };
    } finally {
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      target.dispose();
      out.dispose();
    }
  }

  /** Waits for the GPU to finish the last canvas frame (a one-pixel read does). */
  finish() {
    if (this.canvasTarget) this.pick(0, 0);
  }

  /** The object at canvas pixel (x, y) (y down) of the last canvas frame: its index, or −1. */
  pick(x, y) {
    const gl = this.gl, t = this.canvasTarget;
    if (!t) return -1;
    const sx = clamp(Math.floor(x), 0, t.width - 1) * t.k + (t.k >> 1);
    const sy = (t.height - 1 - clamp(Math.floor(y), 0, t.height - 1)) * t.k + (t.k >> 1);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, t.fbo);
    gl.readBuffer(gl.COLOR_ATTACHMENT1);
    const id = new Uint32Array(4);
    gl.readPixels(sx, sy, 1, 1, gl.RGBA_INTEGER, gl.UNSIGNED_INT, id);
    gl.readBuffer(gl.COLOR_ATTACHMENT0);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    return id[0] - 1;
  }

  triangleCount() {
    if (!this.model) return 0;
    let n = 0;
    for (const o of this.model.objects) {
      if (o.kind === 'quad') n += 2;
      else if (o.kind === 'mesh' && this.meshes[o.mesh]) n += this.meshes[o.mesh].triangles;
    }
    return n;
  }
}

// ============================================================================================
// Editing: what the sliders change in desc and in the model
// ============================================================================================

/**
 * The editable parameters of each description material type: the key in desc, the key in the
 * preview model's material, the kind of control, and the renderer's default when desc omits it
 * (docs/scene-format.md, "Materials").
 */
const EMISSION_PARAM = { key: 'emission', model: 'emission', label: 'emission', kind: 'hdr', def: 0 };
const MATERIAL_PARAMS = {
  phong: [
    { key: 'ka', model: 'ka', label: 'K_A', kind: 'color', def: 0 },
    { key: 'kd', model: 'kd', label: 'K_D', kind: 'color', def: 0.5 },
    { key: 'ks', model: 'ks', label: 'K_S', kind: 'color', def: 0 },
    { key: 'shininess', model: 'shininess', label: 'n', kind: 'shininess', def: 1 },
    EMISSION_PARAM,
  ],
  diffuse: [
    { key: 'reflectance', model: 'kd', label: 'K_D', kind: 'color', def: 0.5 },
    EMISSION_PARAM,
  ],
  pbr: [
    { key: 'base_color', model: 'base_color', label: 'base colour', kind: 'color', def: 0.8 },
    { key: 'metallic', model: 'metallic', label: 'metallic', kind: 'unit', def: 0 },
    { key: 'roughness', model: 'roughness', label: 'roughness', kind: 'unit', def: 0.5 },
    { key: 'transmission', model: 'transmission', label: 'transmission', kind: 'unit', def: 0 },
    EMISSION_PARAM,
  ],
  emitter: [
    { key: 'radiance', model: 'emission', label: 'radiance', kind: 'hdr', def: 0 },
  ],
};
/** Other types (mirror, dielectric, conductor, measured): only their emission is edited here. */
const OTHER_MATERIAL_PARAMS = [EMISSION_PARAM];

/** The constant colour of a model texture, or null for checkers and images. */
function modelConstant(t) {
  if (t === null || t === undefined) return [0, 0, 0];
  if (t.constant !== undefined) return toRgb(t.constant);
  return null;
}

// ============================================================================================
// The application
// ============================================================================================

const EDIT_DEBOUNCE_MS = 150;
/** After the last interaction, the preview is drawn again at k = 4. */
const IDLE_REDRAW_MS = 200;
const K_INTERACTIVE = 2, K_IDLE = 4, K_PIXELS = 4;
/** Time budgets of a canvas frame (ms): the supersampling drops below k where the GPU (or a
 * software GL, a thousand times slower) would take longer. */
const BUDGET_INTERACTIVE_MS = 30, BUDGET_IDLE_MS = 250;
/** Canvas pixels beyond this are not worth their cost: the backing store is scaled down. */
const MAX_CANVAS_PIXELS = 2.4e6;

class Studio {
  constructor() {
    const params = new URLSearchParams(location.search);
    this.api = new Api(params.get('token'));
    this.$ = (id) => document.getElementById(id);
    this.desc = null;
    this.model = null;
    this.label = '';
    this.selected = -1;         // object index
    this.selectedLight = -1;    // model light index
    this.terms = [1, 1, 1, 1];
    this.loadSeq = 0;
    this.readyState = deferred();
    this.readyDone = false;
    this.frameTimes = [];
    this.interactingUntil = 0;
    this.needsDraw = false;
    this.idleTimer = 0;
    this.lastK = 0;

    // Edits: a debounce timer, at most one POST in flight; `editSeq` counts local edits so that
    // an answer older than the latest edit does not overwrite it.
    this.editSeq = 0;
    this.editTimer = 0;
    this.editInFlight = false;
    this.editAgain = false;
    this.idleWaiters = [];

    // Server renders.
    this.job = null;            // id of the render this page started
    this.rendering = false;
    this.renderSettings = null;
    this.jobEvents = new Map(); // job → its latest event (events may come before POST's answer)
    this.jobSpp = new Map();    // job → samples per pixel of its latest finished pass
    this.jobWaiters = new Map();
    this.lastRenderImage = null;
    this.split = false;
    this.splitAt = 0.5;
    this.bindings = [];         // panel controls to refresh from desc/model

    this.initDom();
    try {
      this.renderer = new PreviewRenderer(this.$('preview'));
      this.$('preview').addEventListener('webglcontextlost', (e) => {
        e.preventDefault();
        this.showError('The WebGL context was lost (GPU reset?): reload the page.');
      });
    } catch (e) {
      this.renderer = null;
      this.showError(e.message);
      this.readyDone = true;
      this.readyState.reject(e);
    }
    this.openEvents();
    this.loadBuiltins();
    this.api.json('GET', '/api/scene').then((res) => this.loadScene(res), (e) => {
      this.showError(e.message);
      if (!this.readyDone) { this.readyDone = true; this.readyState.reject(e); }
    });
  }

  // ------------------------------------------------------------------------ scene loading

  /** Loads a {label, desc, preview} answer: fetches its meshes and images, then shows it. */
  async loadScene(res) {
    const seq = ++this.loadSeq;
    this.setStatus('st-msg', 'loading…');
    try {
      if (!res || !res.preview || !res.desc) throw new Error('the server sent no scene');
      const { meshes, textures } = await this.fetchBuffers(res.preview);
      if (seq !== this.loadSeq) return;
      this.desc = res.desc;
      this.label = res.label || '';
      this.model = res.preview;
      if (this.renderer) this.renderer.setScene(this.model, meshes, textures);
      this.selected = -1;
      this.selectedLight = -1;
      this.resetRenderView();
      this.layout();
      this.buildPanels();
      this.showTonemap();
      this.setStatus('st-scene', this.label);
      const builtin = /^<built-in (.*)>$/.exec(this.label);
      const select = this.$('scene-select');
      select.value = builtin && Array.from(select.options).some((o) => o.value === builtin[1]) ? builtin[1] : '';
      this.setStatus('st-tris', this.renderer ? `${this.renderer.triangleCount().toLocaleString()} triangles` : '');
      this.setStatus('st-msg', '');
      this.hideError();
      if (Array.isArray(res.notes) && res.notes.length) this.showInfo(res.notes.join(' · '));
      if (this.renderer && this.renderer.warnings.length) this.showInfo(this.renderer.warnings.splice(0).join(' · '));
      this.drawNow(K_IDLE, BUDGET_IDLE_MS, true);
      if (!this.readyDone && this.renderer) { this.readyDone = true; this.readyState.resolve(); }
    } catch (e) {
      if (seq !== this.loadSeq) return;
      this.setStatus('st-msg', '');
      this.showError(e.message);
      if (!this.readyDone) { this.readyDone = true; this.readyState.reject(e); }
    }
  }

  async fetchBuffers(model) {
    const meshes = await Promise.all((model.meshes || []).map((_, i) => this.api.binary(`/api/mesh/${i}`).then(decodeMesh)));
    const textures = await Promise.all((model.textures || []).map((_, i) => this.api.binary(`/api/texture/${i}`).then(decodeTexture)));
    return { meshes, textures };
  }

  async loadBuiltins() {
    try {
      const res = await this.api.json('GET', '/api/scenes');
      const select = this.$('scene-select');
      for (const name of res.builtins || []) select.append(el('option', { value: name, text: name }));
      const builtin = /^<built-in (.*)>$/.exec(this.label);
      if (builtin) select.value = builtin[1];
    } catch (e) {
      this.showError(e.message);
    }
  }

  async openBuiltin(name) {
    try {
      this.setStatus('st-msg', `opening ${name}…`);
      const res = await this.api.json('POST', '/api/open', { builtin: name });
      this.afterOpen();
      await this.loadScene(res);
    } catch (e) {
      this.setStatus('st-msg', '');
      this.showError(e.message);
    }
  }

  async uploadFile(file) {
    try {
      this.setStatus('st-msg', `uploading ${file.name}…`);
      const r = await this.api.fetch('POST', '/api/upload?name=' + encodeURIComponent(file.name), file, 'application/octet-stream');
      const res = await r.json();
      if (res && typeof res.error === 'string') throw new ApiError(res.error);
      this.afterOpen();
      await this.loadScene(res);
    } catch (e) {
      this.setStatus('st-msg', '');
      this.showError(e.message);
    }
  }

  /** Opening another scene stops its render on the server; forget ours and pending edits. */
  afterOpen() {
    clearTimeout(this.editTimer);
    this.editTimer = 0;
    this.editSeq++;
    this.setRendering(false);
    this.job = null;
    this.$('scene-select').value = '';
  }

  /** An edit's answer: the server's model replaces ours (fetching buffers if they changed). */
  async applyServerModel(preview, keptBvh) {
    const geometryChanged = keptBvh === false
      || JSON.stringify(preview.meshes) !== JSON.stringify(this.model.meshes)
      || JSON.stringify(preview.textures) !== JSON.stringify(this.model.textures);
    if (geometryChanged && ((preview.meshes || []).length || (preview.textures || []).length)) {
      const seq = this.editSeq;
      const { meshes, textures } = await this.fetchBuffers(preview);
      if (seq !== this.editSeq) return false;
      this.model = preview;
      this.renderer.setScene(preview, meshes, textures);
    } else {
      this.model = preview;
      this.renderer.setModel(preview);
    }
    if (this.selected >= this.model.objects.length) this.selected = -1;
    if (this.selectedLight >= this.model.lights.length) this.selectedLight = -1;
    this.setStatus('st-tris', `${this.renderer.triangleCount().toLocaleString()} triangles`);
    this.refreshPanels();
    this.showTonemap();
    this.requestDraw();
    return true;
  }

  // ------------------------------------------------------------------------ edits

  /** Call after changing desc and the model locally: redraws now, posts the edit soon. */
  edited(what) {
    this.editSeq++;
    this.renderer.update(this.model, what);
    this.requestDraw(true);
    this.drawOverlay();
    clearTimeout(this.editTimer);
    this.editTimer = setTimeout(() => { this.editTimer = 0; this.flushEdit(); }, EDIT_DEBOUNCE_MS);
  }

  async flushEdit() {
    if (this.editInFlight) { this.editAgain = true; return; }
    this.editInFlight = true;
    const seq = this.editSeq;
    const desc = this.desc;
    try {
      const res = await this.api.json('POST', '/api/edit', { desc });
      // Only the answer to the latest edit counts; a newer one is on its way.
      if (seq === this.editSeq && desc === this.desc && res.preview) {
        if (await this.applyServerModel(res.preview, res.kept_bvh)) {
          this.hideError();
          // The edit stopped the render on the server: start it again on the edited scene
          // (still "in flight", so that the stop's event is not taken for the user's).
          if (this.rendering && this.renderSettings) await this.startRender(this.renderSettings.integrator, this.renderSettings.spp, true).catch(() => {});
        }
      }
    } catch (e) {
      if (desc === this.desc) {
        this.showError(e.message);
        // The server stops a render before it reads an edit: this one is not restarted.
        if (this.rendering) {
          this.setRendering(false);
          this.setStatus('st-render', 'render stopped: the edit was refused');
        }
      }
    } finally {
      this.editInFlight = false;
      if (this.editAgain) { this.editAgain = false; this.flushEdit(); } else this.checkIdle();
    }
  }

  checkIdle() {
    if (this.editTimer || this.editInFlight) return;
    const waiters = this.idleWaiters.splice(0);
    waiters.forEach((w) => w());
  }

  idle() {
    return new Promise((resolve) => { this.idleWaiters.push(resolve); this.checkIdle(); });
  }

  /** Sets a material parameter `p` of model material `mi` to `value` (rgb or number). */
  setMaterialParam(mi, p, value) {
    const mat = this.model.materials[mi];
    const d = resolvePath(this.desc, mat.desc_path);
    if (!d || typeof d !== 'object') return;
    if (p.kind === 'color' || p.kind === 'hdr') {
      d[p.key] = descColor(value);
      mat[p.model] = { constant: value.slice() };
    } else {
      d[p.key] = tidy(value);
      mat[p.model] = value;
    }
    this.edited('materials');
  }

  /** The description entry of model light `l` (an area light's path may name its shape). */
  lightDesc(l) {
    const node = resolvePath(this.desc, l.desc_path);
    if (l.type === 'area' && node && node.type !== 'area' && /\.shape$/.test(l.desc_path || '')) {
      const parent = resolvePath(this.desc, l.desc_path.replace(/\.shape$/, ''));
      if (parent && parent.type === 'area') return parent;
    }
    return node;
  }

  /** Moves model light `i` (a point or spot) to `position`: the path of dragging its marker. */
  setLightPosition(i, position) {
    const light = this.model && this.model.lights[i];
    if (!light || light.type !== 'point') throw new Error(`light ${i} is not a point or spot light`);
    const d = resolvePath(this.desc, light.desc_path);
    if (!d || typeof d !== 'object') throw new Error(`light ${i} has no entry in the description to edit`);
    const p = position.map(Number);
    if (!vec.finite(p)) throw new Error('a position is three finite numbers');
    light.position = p.slice();
    d.position = p.slice();
    // A spot aimed at a target turns as it moves (its axis is target − position).
    if (light.spot && Array.isArray(d.target)) {
      const axis = vec.normalize(vec.sub(d.target, p));
      if (vec.finite(axis)) light.spot.axis = axis;
    }
    this.edited('lights');
  }

  // ------------------------------------------------------------------------ display

  /** The toolbar's display transform: film.tonemap in desc (left out for clamp, the default)
   * and in the model; the preview shows it at once and the server's PNGs once the edit is in. */
  setTonemap(name) {
    if (!this.model || !this.desc || !TONEMAPS.includes(name)) return;
    if (!this.desc.film || typeof this.desc.film !== 'object') this.desc.film = {};
    if (name === 'clamp') delete this.desc.film.tonemap; else this.desc.film.tonemap = name;
    this.model.film.tonemap = name;
    this.edited('film');
  }

  /** The toolbar's select shows the model's display transform. */
  showTonemap() {
    this.$('tonemap').value = TONEMAPS[tonemapIndex(this.model && this.model.film)];
  }

  // ------------------------------------------------------------------------ camera

  /** The desc camera and its up vector (default +y, docs/scene-format.md). */
  descCamera() {
    const c = this.desc.camera;
    return { c, up: Array.isArray(c.up) ? c.up : [0, 1, 0] };
  }

  /** Applies a new eye and target: desc first, then the model's frame (CameraFrame::look_at). */
  setCamera(position, lookAt, height) {
    const { c, up } = this.descCamera();
    const pos = position.map(tidy), look = lookAt.map(tidy);
    const frame = lookAtFrame(pos, look, up);
    if (!frame) return false;
    c.position = pos;
    c.look_at = look;
    const cam = this.model.camera;
    if (height !== undefined && cam.type === 'orthographic') {
      const h = tidy(height);
      const ratio = h / (2 * cam.half_height);
      c.height = h;
      cam.height = h;
      cam.half_width *= ratio;
      cam.half_height = h / 2;
    }
    cam.position = pos;
    cam.look_at = look;
    Object.assign(cam, frame);
    this.edited('camera');
    return true;
  }

  orbit(dx, dy) {
    const { c, up } = this.descCamera();
    if (!Array.isArray(c.position) || !Array.isArray(c.look_at)) return;
    const upN = vec.normalize(up);
    let offset = vec.sub(c.position, c.look_at);
    offset = vec.rotate(offset, upN, -dx * 0.008);
    const right = vec.normalize(vec.cross(vec.scale(offset, -1), upN));
    const turned = vec.rotate(offset, right, -dy * 0.008);
    // Stop short of the poles, where the frame would flip about up.
    const cos = vec.dot(vec.normalize(turned), upN);
    if (vec.finite(right) && Math.abs(cos) < 0.995) offset = turned;
    this.setCamera(vec.add(c.look_at, offset), c.look_at);
  }

  pan(dx, dy) {
    const { c } = this.descCamera();
    const cam = this.model.camera;
    const cssH = this.$('preview').clientHeight || 1;
    // Scene units per CSS pixel at the target's depth.
    const dist = cam.type === 'orthographic' ? 1 : vec.length(vec.sub(c.look_at, c.position));
    const unit = 2 * cam.half_height * dist / cssH;
    const move = vec.add(vec.scale(cam.right, -dx * unit), vec.scale(cam.up, dy * unit));
    this.setCamera(vec.add(c.position, move), vec.add(c.look_at, move));
  }

  zoom(delta) {
    const { c } = this.descCamera();
    const cam = this.model.camera;
    const factor = Math.exp(clamp(delta, -300, 300) * 0.0015);
    if (cam.type === 'orthographic') {
      const h = (typeof c.height === 'number' ? c.height : 2 * cam.half_height) * factor;
      this.setCamera(c.position, c.look_at, h);
      return;
    }
    const offset = vec.sub(c.position, c.look_at);
    const len = vec.length(offset);
    if (!(len * factor > 1e-4)) return;
    this.setCamera(vec.add(c.look_at, vec.scale(offset, factor)), c.look_at);
  }

  // ------------------------------------------------------------------------ drawing

  /** Draws at the next animation frame; `interacting` draws at k = 2 and k = 4 once idle. */
  requestDraw(interacting = false) {
    if (interacting) this.interactingUntil = performance.now() + IDLE_REDRAW_MS;
    if (this.needsDraw) return;
    this.needsDraw = true;
    requestAnimationFrame(() => {
      this.needsDraw = false;
      const busy = performance.now() < this.interactingUntil;
      if (busy) this.drawNow(K_INTERACTIVE, BUDGET_INTERACTIVE_MS, false);
      else this.drawNow(K_IDLE, BUDGET_IDLE_MS, true);
      if (busy) {
        clearTimeout(this.idleTimer);
        this.idleTimer = setTimeout(() => this.requestDraw(), IDLE_REDRAW_MS + 10);
      }
    });
  }

  /**
   * Draws the canvas now with up to k × k samples per pixel, fewer where the last measured
   * cost per sample says the frame would exceed `budget` ms. A `measure`d frame waits for the
   * GPU to learn that cost (idle frames only: interactive ones stay pipelined).
   */
  drawNow(k, budget, measure) {
    if (!this.renderer || !this.model) return;
    const canvas = this.$('preview');
    const pixels = canvas.width * canvas.height;
    if (this.costPerSample === undefined) {
      // The first frame: one sample per pixel, to learn the cost before spending more.
      k = 1;
      measure = true;
    } else {
      while (k > 1 && pixels * k * k * this.costPerSample > budget) k--;
    }
    const t0 = performance.now();
    try {
      this.renderer.drawCanvas(this.view(), k);
      if (measure) {
        this.renderer.finish();
        const t = performance.now() - t0;
        const first = this.costPerSample === undefined;
        this.costPerSample = t / (pixels * k * k);
        this.frameMs = t;
        // Now that the cost is known, an idle frame with more samples if they fit.
        if (first && pixels * 4 * this.costPerSample <= BUDGET_IDLE_MS) setTimeout(() => this.requestDraw(), 0);
      }
    } catch (e) {
      this.showError(`preview: ${e.message}`);
      return;
    }
    this.lastK = this.renderer.canvasTarget ? this.renderer.canvasTarget.k : k;
    this.drawOverlay();
    this.frameTimes.push(t0);
    while (this.frameTimes.length && this.frameTimes[0] < t0 - 1000) this.frameTimes.shift();
    const n = this.frameTimes.length;
    const fps = n > 2 ? `${Math.round((n - 1) * 1000 / (t0 - this.frameTimes[0]))} fps` : this.frameMs !== undefined ? `${this.frameMs.toFixed(1)} ms/frame` : '';
    this.setStatus('st-fps', `${fps} · ${canvas.width}×${canvas.height} @${this.lastK}×${this.lastK}`);
  }

  view() {
    return { terms: this.terms.slice(), selected: this.selected, outline: Math.max(1, Math.round(window.devicePixelRatio || 1)) };
  }

  /** Sizes the viewport to the film's aspect inside the available area, the canvas to its pixels. */
  layout() {
    if (!this.model) return;
    const area = this.$('viewport-area'), vp = this.$('viewport');
    const { width: fw, height: fh } = this.model.film;
    const aw = Math.max(area.clientWidth - 16, 16), ah = Math.max(area.clientHeight - 16, 16);
    const s = Math.min(aw / fw, ah / fh);
    const cssW = Math.max(1, Math.floor(fw * s)), cssH = Math.max(1, Math.floor(fh * s));
    vp.style.width = cssW + 'px';
    vp.style.height = cssH + 'px';
    let dpr = window.devicePixelRatio || 1;
    if (cssW * cssH * dpr * dpr > MAX_CANVAS_PIXELS) dpr = Math.sqrt(MAX_CANVAS_PIXELS / (cssW * cssH));
    const canvas = this.$('preview'), overlay = this.$('overlay');
    const w = Math.max(1, Math.round(cssW * dpr)), h = Math.max(1, Math.round(cssH * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    const ow = Math.round(cssW * (window.devicePixelRatio || 1)), oh = Math.round(cssH * (window.devicePixelRatio || 1));
    if (overlay.width !== ow || overlay.height !== oh) { overlay.width = ow; overlay.height = oh; }
    this.updateSplit();
    this.requestDraw();
  }

  /** Light markers over the preview (points and spots can be dragged). */
  drawOverlay() {
    const overlay = this.$('overlay');
    const ctx = overlay.getContext('2d');
    ctx.clearRect(0, 0, overlay.width, overlay.height);
    if (!this.model) return;
    const cam = this.model.camera, dpr = overlay.width / (overlay.clientWidth || overlay.width);
    this.markers = [];
    this.model.lights.forEach((l, i) => {
      let p = null;
      if (l.type === 'point') p = l.position;
      else if (l.type === 'area' && l.points && l.points.length) p = vec.scale(l.points.reduce((s, q) => vec.add(s, q.position), [0, 0, 0]), 1 / l.points.length);
      if (!p) return;
      const f = projectToFilm(cam, p);
      if (!f) return;
      const x = f[0] * overlay.clientWidth, y = f[1] * overlay.clientHeight;
      this.markers.push({ light: i, x, y, draggable: l.type === 'point' && !!l.desc_path });
      const selected = i === this.selectedLight;
      ctx.save();
      ctx.scale(dpr, dpr);
      if (l.type === 'point' && l.spot) {
        // The spot's axis, a short stroke from the marker.
        const tip = projectToFilm(cam, vec.add(p, vec.scale(l.spot.axis, 0.15 * this.sceneSize())));
        if (tip) {
          ctx.strokeStyle = selected ? '#ffb347' : 'rgba(255, 220, 120, 0.7)';
          ctx.lineWidth = 1.5;
          ctx.beginPath();
          ctx.moveTo(x, y);
          ctx.lineTo(tip[0] * overlay.clientWidth, tip[1] * overlay.clientHeight);
          ctx.stroke();
        }
      }
      ctx.beginPath();
      if (l.type === 'area') ctx.rect(x - 5, y - 5, 10, 10);
      else ctx.arc(x, y, selected ? 7 : 5.5, 0, 2 * Math.PI);
      ctx.fillStyle = selected ? 'rgba(255, 179, 71, 0.9)' : 'rgba(255, 230, 140, 0.55)';
      ctx.strokeStyle = 'rgba(0, 0, 0, 0.8)';
      ctx.lineWidth = 1.5;
      ctx.fill();
      ctx.stroke();
      ctx.restore();
    });
  }

  /** A length of the scene's size (for gizmos). */
  sceneSize() {
    const { c } = this.descCamera();
    if (Array.isArray(c.position) && Array.isArray(c.look_at)) return vec.length(vec.sub(c.position, c.look_at)) || 1;
    return 1;
  }

  // ------------------------------------------------------------------------ renders

  openEvents() {
    if (typeof EventSource === 'undefined') return;
    const source = new EventSource(this.api.url('/api/render/events'));
    source.onmessage = (e) => {
      let data;
      try { data = JSON.parse(e.data); } catch (_) { return; }
      this.onRenderEvent(data);
    };
    this.events = source;
  }

  /**
   * One Server-Sent Event of the render stream: a finished pass ({spp, image, …}), progress
   * within a pass (spp null, `progress` the fraction of all passes), {stopped, done} or {error}.
   * Events of other jobs only settle a promise still waiting for them.
   */
  onRenderEvent(data) {
    if (!data || data.job === undefined || data.idle) return;
    const job = data.job;
    if (typeof data.spp === 'number') this.jobSpp.set(job, data.spp);
    // A stopped job's final event carries the samples it got to.
    const event = data.done && typeof data.spp !== 'number' ? Object.assign({}, data, { spp: this.jobSpp.get(job) || 0 }) : data;
    this.jobEvents.delete(job);
    this.jobEvents.set(job, event);
    // Events hold images: keep those of the last few jobs only (edits restart renders often).
    while (this.jobEvents.size > 4) this.jobEvents.delete(this.jobEvents.keys().next().value);
    if (job !== this.job) {
      if (event.done || event.error) this.finishWaiter(event);
      return;
    }
    if (event.error) {
      this.showError(`render: ${event.error}`);
      this.setRendering(false);
      this.setStatus('st-render', 'render failed');
      this.finishWaiter(event);
      return;
    }
    if (event.stopped) {
      // Our own edit stopped it: the render restarts once the edit is answered.
      if ((this.editTimer || this.editInFlight) && this.stopRequested !== job) return;
      this.setRendering(false);
      this.setStatus('st-render', `render stopped at ${event.spp} spp`);
      this.finishWaiter(event);
      return;
    }
    if (typeof event.image === 'string' && event.image.startsWith('data:')) {
      this.lastRenderImage = event.image;
      this.$('render-img').src = event.image;
      this.$('render-layer').hidden = !this.split;
      this.setDownloads(true);
    }
    const parts = [`${this.jobSpp.get(job) || 0}/${event.target ?? '?'} spp`];
    if (!event.done && typeof event.progress === 'number') parts.push(`${Math.floor(100 * event.progress)} %`);
    if (typeof event.samples_per_second === 'number') parts.push(`${formatRate(event.samples_per_second)} samples/s`);
    if (event.done) parts.push(`done in ${formatSeconds(event.seconds)}`);
    else if (typeof event.eta === 'number') parts.push(`ETA ${formatSeconds(event.eta)}`);
    this.setStatus('st-render', 'render ' + parts.join(' · '));
    if (event.done) {
      this.setRendering(false);
      this.finishWaiter(event);
    }
  }

  finishWaiter(data) {
    const w = this.jobWaiters.get(data.job);
    if (!w) return;
    this.jobWaiters.delete(data.job);
    if (data.error) w.reject(new Error(data.error)); else w.resolve(data);
  }

  /** Starts a render of the current desc; resolves with its job id. */
  async startRender(integrator, spp, restart = false) {
    this.renderSettings = { integrator, spp };
    try {
      const previous = this.job;
      // Spectral mode from the toolbar; unchecked leaves the description's own setting.
      const spectral = document.getElementById('spectral');
      const body = { desc: this.desc, integrator, spp };
      if (spectral && spectral.checked) body.spectral = true;
      const res = await this.api.json('POST', '/api/render', body);
      this.job = res.job;
      // A restart carries on the render someone is waiting for.
      const waiter = this.jobWaiters.get(previous);
      if (restart && waiter && previous !== res.job) {
        this.jobWaiters.delete(previous);
        this.jobWaiters.set(res.job, waiter);
      }
      this.setRendering(true);
      if (!restart) this.setSplit(true);
      this.setStatus('st-render', `render 0/${spp} spp`);
      // The first events may have come before this answer.
      const early = this.jobEvents.get(res.job);
      if (early) this.onRenderEvent(early);
      return res.job;
    } catch (e) {
      this.showError(e.message);
      this.setRendering(false);
      throw e;
    }
  }

  async stopRender() {
    this.setRendering(false);
    this.stopRequested = this.job;
    this.setStatus('st-render', 'render stopped');
    try {
      await this.api.json('POST', '/api/render/stop');
    } catch (e) {
      this.showError(e.message);
    }
  }

  setRendering(on) {
    this.rendering = on;
    this.$('stop-btn').disabled = !on;
    this.$('render-btn').textContent = on ? 'Restart' : 'Render';
  }

  /** The render of the studio's own hook: resolves with the final event. */
  async renderHook(integrator = 'path', spp = 64) {
    this.$('integrator').value = integrator;
    this.$('spp').value = String(spp);
    const job = await this.startRender(integrator, spp);
    const early = this.jobEvents.get(job);
    if (early && (early.done || early.error)) {
      if (early.error) throw new Error(early.error);
      return early;
    }
    const d = deferred();
    this.jobWaiters.set(job, d);
    return d.promise;
  }

  async renderImage() {
    if (!this.lastRenderImage) throw new Error('nothing rendered yet');
    const blob = await (await fetch(this.lastRenderImage)).blob();
    const bitmap = await createImageBitmap(blob, { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
    const canvas = document.createElement('canvas');
    canvas.width = bitmap.width;
    canvas.height = bitmap.height;
    const ctx = canvas.getContext('2d', { willReadFrequently: true });
    ctx.drawImage(bitmap, 0, 0);
    const image = ctx.getImageData(0, 0, bitmap.width, bitmap.height);
    return { width: image.width, height: image.height, data: new Uint8Array(image.data.buffer) };
  }

  resetRenderView() {
    this.lastRenderImage = null;
    this.$('render-img').removeAttribute('src');
    this.$('render-layer').hidden = true;
    this.setDownloads(false);
    this.setStatus('st-render', '');
  }

  setDownloads(on) {
    for (const [id, path] of [['dl-png', '/api/render.png'], ['dl-exr', '/api/render.exr']]) {
      const a = this.$(id);
      a.classList.toggle('disabled', !on);
      if (on) a.href = this.api.url(path); else a.removeAttribute('href');
    }
  }

  // ------------------------------------------------------------------------ split view

  setSplit(on) {
    this.split = on;
    this.$('split-toggle').checked = on;
    this.$('divider').hidden = !on;
    this.$('render-layer').hidden = !on || !this.lastRenderImage;
    this.updateSplit();
  }

  updateSplit() {
    const pct = (100 * this.splitAt).toFixed(3);
    this.$('render-layer').style.clipPath = `inset(0 0 0 ${pct}%)`;
    this.$('divider').style.left = `${pct}%`;
  }

  // ------------------------------------------------------------------------ DOM

  initDom() {
    const $ = this.$;
    $('scene-select').addEventListener('change', (e) => { if (e.target.value) this.openBuiltin(e.target.value); });
    $('open-file').addEventListener('click', () => $('file-input').click());
    $('file-input').addEventListener('change', (e) => {
      const f = e.target.files && e.target.files[0];
      if (f) this.uploadFile(f);
      e.target.value = '';
    });
    $('save-scene').addEventListener('click', () => this.saveScene());
    $('render-btn').addEventListener('click', () => {
      const spp = Math.max(1, Math.floor(Number($('spp').value) || 64));
      this.startRender($('integrator').value, spp).catch(() => {});
    });
    $('stop-btn').addEventListener('click', () => this.stopRender());
    $('tonemap').addEventListener('change', (e) => this.setTonemap(e.target.value));
    for (const [i, id] of ['term-emission', 'term-ambient', 'term-diffuse', 'term-specular'].entries()) {
      $(id).addEventListener('change', (e) => { this.terms[i] = e.target.checked ? 1 : 0; this.requestDraw(); });
    }
    $('split-toggle').addEventListener('change', (e) => this.setSplit(e.target.checked));
    $('message-close').addEventListener('click', () => this.hideError());
    for (const id of ['dl-png', 'dl-exr']) {
      $(id).addEventListener('click', (e) => { if ($(id).classList.contains('disabled')) e.preventDefault(); });
    }

    // The divider between preview and render.
    const divider = $('divider');
    divider.addEventListener('pointerdown', (e) => {
      e.stopPropagation();
      divider.setPointerCapture(e.pointerId);
      const move = (ev) => {
        const r = $('viewport').getBoundingClientRect();
        this.splitAt = clamp((ev.clientX - r.left) / r.width, 0, 1);
        this.updateSplit();
      };
      const up = () => { divider.removeEventListener('pointermove', move); divider.removeEventListener('pointerup', up); };
      divider.addEventListener('pointermove', move);
      divider.addEventListener('pointerup', up);
    });

    this.initViewportInput();

    // Drag and drop of scene files anywhere on the page.
    let dragDepth = 0;
    document.addEventListener('dragenter', (e) => { if (hasFiles(e)) { dragDepth++; $('drop-hint').hidden = false; e.preventDefault(); } });
    document.addEventListener('dragleave', () => { dragDepth = Math.max(0, dragDepth - 1); if (!dragDepth) $('drop-hint').hidden = true; });
    document.addEventListener('dragover', (e) => { if (hasFiles(e)) e.preventDefault(); });
    document.addEventListener('drop', (e) => {
      e.preventDefault();
      dragDepth = 0;
      $('drop-hint').hidden = true;
      const f = e.dataTransfer && e.dataTransfer.files && e.dataTransfer.files[0];
      if (f) this.uploadFile(f);
    });

    new ResizeObserver(() => this.layout()).observe($('viewport-area'));
    window.addEventListener('resize', () => this.layout());
  }

  initViewportInput() {
    const vp = this.$('viewport');
    vp.addEventListener('contextmenu', (e) => e.preventDefault());
    let drag = null;
    vp.addEventListener('pointerdown', (e) => {
      if (!this.model || e.target === this.$('divider')) return;
      // Leave any panel input being typed in (its value is then applied and shown again).
      if (document.activeElement instanceof HTMLElement) document.activeElement.blur();
      const r = vp.getBoundingClientRect();
      const x = e.clientX - r.left, y = e.clientY - r.top;
      const marker = e.button === 0 && !e.shiftKey ? this.markerAt(x, y) : null;
      let mode = e.button === 2 || e.button === 1 || e.shiftKey ? 'pan' : 'orbit';
      if (marker) {
        mode = marker.draggable ? 'light' : 'select-light';
        this.selectLight(marker.light);
      }
      drag = { mode, x0: x, y0: y, x, y, moved: false, id: e.pointerId };
      if (mode === 'light') {
        // Keep the grab offset so the light does not jump to the pointer.
        const light = this.model.lights[marker.light];
        const hit = this.pointerOnLightPlane(x, y, light.position);
        drag.light = marker.light;
        drag.offset = hit ? vec.sub(light.position, hit) : [0, 0, 0];
      }
      vp.setPointerCapture(e.pointerId);
      e.preventDefault();
    });
    vp.addEventListener('pointermove', (e) => {
      if (!drag || e.pointerId !== drag.id) return;
      const r = vp.getBoundingClientRect();
      const x = e.clientX - r.left, y = e.clientY - r.top;
      const dx = x - drag.x, dy = y - drag.y;
      if (Math.abs(x - drag.x0) + Math.abs(y - drag.y0) > 3) drag.moved = true;
      drag.x = x;
      drag.y = y;
      if (!drag.moved || (dx === 0 && dy === 0)) return;
      if (drag.mode === 'orbit') this.orbit(dx, dy);
      else if (drag.mode === 'pan') this.pan(dx, dy);
      else if (drag.mode === 'light') {
        const light = this.model.lights[drag.light];
        const hit = light && this.pointerOnLightPlane(x, y, light.position);
        if (hit) this.setLightPosition(drag.light, vec.add(hit, drag.offset).map((v) => tidy(v)));
        this.refreshPanels();
      }
    });
    const end = (e) => {
      if (!drag || e.pointerId !== drag.id) return;
      if (!drag.moved && drag.mode === 'orbit' && e.button === 0) {
        const r = vp.getBoundingClientRect();
        this.selectAt(drag.x0 / r.width, drag.y0 / r.height);
      }
      drag = null;
    };
    vp.addEventListener('pointerup', end);
    vp.addEventListener('pointercancel', () => { drag = null; });
    vp.addEventListener('wheel', (e) => {
      if (!this.model) return;
      e.preventDefault();
      const scale = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
      this.zoom(e.deltaY * scale);
    }, { passive: false });
  }

  markerAt(x, y) {
    let best = null, bestD = 10;
    for (const m of this.markers || []) {
      const d = Math.hypot(m.x - x, m.y - y);
      if (d < bestD) { best = m; bestD = d; }
    }
    return best;
  }

  /** Where the pointer's camera ray meets the plane through `p` facing the camera. */
  pointerOnLightPlane(x, y, p) {
    const vp = this.$('viewport');
    const cam = this.model.camera;
    const { o, d } = cameraRay(cam, x / vp.clientWidth, y / vp.clientHeight);
    const denom = vec.dot(d, cam.forward);
    if (Math.abs(denom) < 1e-9) return null;
    const t = vec.dot(vec.sub(p, o), cam.forward) / denom;
    if (!(t > 0)) return null;
    return vec.add(o, vec.scale(d, t));
  }

  /** Selects the object under film point (fx, fy) of the canvas. */
  selectAt(fx, fy) {
    const canvas = this.$('preview');
    const index = this.renderer ? this.renderer.pick(fx * canvas.width, fy * canvas.height) : -1;
    this.selected = index;
    this.buildSelectionPanel();
    this.requestDraw();
  }

  selectLight(i) {
    this.selectedLight = i;
    this.buildLightPanel();
    this.drawOverlay();
  }

  saveScene() {
    if (!this.desc) return;
    const blob = new Blob([JSON.stringify(this.desc, null, 2) + '\n'], { type: 'application/json' });
    const base = (this.label || 'scene').replace(/^<built-in (.*)>$/, '$1').replace(/\.[^.]*$/, '').replace(/[^\w.-]+/g, '_') || 'scene';
    const a = el('a', { href: URL.createObjectURL(blob), download: base + '.json' });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }

  // ------------------------------------------------------------------------ messages

  showError(message) {
    this.$('message-text').textContent = message;
    this.$('messages').hidden = false;
    this.setStatus('st-msg', '');
  }

  hideError() {
    this.$('messages').hidden = true;
  }

  showInfo(message) {
    this.setStatus('st-msg', message);
    clearTimeout(this.infoTimer);
    this.infoTimer = setTimeout(() => this.setStatus('st-msg', ''), 8000);
  }

  setStatus(id, text) {
    const e = this.$(id);
    if (e) e.textContent = text;
  }

  // ------------------------------------------------------------------------ panels

  buildPanels() {
    this.buildSelectionPanel();
    this.buildLightList();
    this.buildLightPanel();
  }

  /** Updates every control from desc and the model (after the server's answer). */
  refreshPanels() {
    for (const b of this.bindings) b.sync();
    this.buildLightList();
  }

  /** Drops the bindings of a panel section being rebuilt. */
  dropBindings(section) {
    this.bindings = this.bindings.filter((b) => b.section !== section);
  }

  buildSelectionPanel() {
    const body = this.$('selection-body');
    body.replaceChildren();
    this.dropBindings('selection');
    const o = this.model && this.model.objects[this.selected];
    if (!o) {
      body.append(el('p', { class: 'hint', text: 'Click an object in the view.' }));
      return;
    }
    const mat = this.model.materials[o.material];
    const title = o.desc_path ? `${o.kind} · ${o.desc_path}` : o.kind;
    body.append(el('div', { class: 'title', text: title }));
    if (o.kind === 'mesh' && this.renderer.meshes[o.mesh]) body.append(el('div', { class: 'sub', text: `${this.renderer.meshes[o.mesh].triangles.toLocaleString()} triangles` }));
    if (!mat) return;
    const d = resolvePath(this.desc, mat.desc_path);
    const type = mat.desc_type || (d && d.type) || mat.model;
    body.append(el('div', { class: 'sub', text: `material ${mat.desc_path || '(not in the description)'} · ${type}` }));
    const params = MATERIAL_PARAMS[type] || OTHER_MATERIAL_PARAMS;
    if (!(type in MATERIAL_PARAMS)) {
      const shown = mat.model === 'conductor' ? 'shaded as local shades it; only its emission is edited here' : 'the preview shows its emission only';
      body.append(el('p', { class: 'hint', text: `${type}: ${shown}.` }));
    }
    const mi = o.material;
    for (const p of params) {
      const get = () => {
        const m = this.model.materials[mi], dd = resolvePath(this.desc, m.desc_path);
        const raw = dd && typeof dd === 'object' ? dd[p.key] : undefined;
        if (p.kind === 'color' || p.kind === 'hdr') {
          const constant = modelConstant(m[p.model]);
          if (raw !== undefined && !isConstantColor(raw)) return { readOnly: describeValue(raw) };
          if (raw === undefined && constant === null) return { readOnly: describeModelTexture(m[p.model]) };
          return { value: raw !== undefined ? toRgb(raw) : constant || toRgb(p.def) };
        }
        if (raw !== undefined && typeof raw !== 'number') return { readOnly: describeValue(raw) };
        return { value: raw !== undefined ? raw : (typeof m[p.model] === 'number' ? m[p.model] : p.def) };
      };
      const editable = !!(d && typeof d === 'object');
      const set = (v) => this.setMaterialParam(mi, p, v);
      const control = p.kind === 'color' || p.kind === 'hdr'
        ? colorControl(p.label, get, set, { hdr: p.kind === 'hdr', editable })
        : scalarControl(p.label, get, set, p.kind === 'shininess' ? { min: 0, max: 1000, log: true, editable } : { min: 0, max: 1, step: 0.01, editable });
      control.section = 'selection';
      this.bindings.push(control);
      body.append(control.element);
    }
    if (mat.model === 'phong' && mat.normalized) body.append(el('p', { class: 'hint', text: 'normalized Phong lobe' }));
  }

  buildLightList() {
    const list = this.$('light-list');
    list.replaceChildren();
    if (!this.model) return;
    const ambient = toRgb(this.model.ambient);
    if (ambient.some((c) => c > 0)) list.append(el('li', { class: 'static', text: `ambient I_A ${formatColor(ambient)}` }));
    this.model.lights.forEach((l, i) => {
      const kind = l.type === 'point' ? (l.spot ? 'spot' : l.photometric ? 'photometric' : 'point') : l.type;
      const li = el('li', { class: i === this.selectedLight ? 'selected' : '', onclick: () => this.selectLight(i) },
        el('span', { class: 'kind', text: kind }), el('span', { class: 'path', text: l.desc_path || '' }));
      list.append(li);
    });
    if (!this.model.lights.length) list.append(el('li', { class: 'static', text: 'no lights' }));
  }

  buildLightPanel() {
    this.buildLightList();
    const body = this.$('light-body');
    body.replaceChildren();
    this.dropBindings('light');
    const i = this.selectedLight;
    const l = this.model && this.model.lights[i];
    if (!l) return;
    const desc = () => this.lightDesc(this.model.lights[i]);
    const d = desc();
    const light = () => this.model.lights[i];
    const add = (control) => { control.section = 'light'; this.bindings.push(control); body.append(control.element); };
    // An area light made from an emissive object: its emission is its material's.
    const object = l.type === 'area' && d && d.type !== 'area' ? this.model.objects.findIndex((o) => o.desc_path === l.desc_path) : -1;
    if (object >= 0) {
      body.append(el('p', { class: 'hint' }, 'An emissive object: ',
        el('a', { href: '#', text: 'edit its material', onclick: (e) => { e.preventDefault(); this.selected = object; this.buildSelectionPanel(); this.requestDraw(); } }), '.'));
      return;
    }
    const editable = !!(d && typeof d === 'object' && !Array.isArray(d));
    if (!editable) body.append(el('p', { class: 'hint', text: 'Not in the description: not editable here.' }));

    if (l.type === 'point') {
      add(vectorControl('position', () => ({ value: light().position }), (v) => this.setLightPosition(i, v), { editable }));
    } else if (l.type === 'directional' && editable && Array.isArray(d.direction)) {
      add(vectorControl('direction', () => ({ value: desc().direction }), (v) => {
        const to = vec.normalize(vec.scale(v, -1));
        if (!vec.finite(to)) return;
        desc().direction = v.map(tidy);
        light().to_light = to;
        this.edited('lights');
      }, { editable }));
    }
    // Intensity of punctual lights, radiance of area lights.
    const key = l.type === 'area' ? 'radiance' : 'intensity';
    add(colorControl(key, () => {
      const dd = desc();
      const raw = dd && typeof dd === 'object' ? dd[key] : undefined;
      if (raw !== undefined && !isConstantColor(raw)) return { readOnly: describeValue(raw) };
      if (l.type === 'area') return raw !== undefined ? { value: toRgb(raw) } : { readOnly: 'from the material' };
      return { value: raw !== undefined ? toRgb(raw) : toRgb(light().intensity) };
    }, (v) => {
      const dd = desc();
      const old = dd[key] !== undefined ? toRgb(dd[key]) : [1, 1, 1];
      dd[key] = descColor(v);
      const lm = light();
      if (lm.type === 'area') {
        // The stand-in points carry radiance × area / 64: scale them until the server answers.
        for (const p of lm.points) p.radiance_area = p.radiance_area.map((c, a) => (old[a] > 0 ? c * v[a] / old[a] : c));
      } else {
        lm.intensity = v.slice();
      }
      this.edited('lights');
    }, { hdr: true, editable: editable && (l.type !== 'area' || d.radiance !== undefined) }));

    if (l.type === 'point' && l.spot && editable && d.type === 'spot') {
      const setSpot = () => {
        const dd = desc(), s = light().spot;
        const cutoff = Number(dd.cutoff), falloff = dd.falloff_start !== undefined ? Number(dd.falloff_start) : cutoff;
        s.cos_cutoff = Math.cos(cutoff * Math.PI / 180);
        s.cos_falloff_start = Math.cos(falloff * Math.PI / 180);
        s.exponent = dd.exponent !== undefined ? Number(dd.exponent) : 0;
        this.edited('lights');
      };
      add(scalarControl('cutoff °', () => ({ value: desc().cutoff }), (v) => {
        const dd = desc();
        dd.cutoff = tidy(v);
        // falloff_start ≤ cutoff, or the scene is invalid.
        if (dd.falloff_start !== undefined && dd.falloff_start > dd.cutoff) dd.falloff_start = dd.cutoff;
        setSpot();
      }, { min: 0, max: 90, step: 0.1, editable }));
      add(scalarControl('falloff start °', () => ({ value: desc().falloff_start !== undefined ? desc().falloff_start : desc().cutoff }), (v) => {
        const dd = desc();
        dd.falloff_start = tidy(Math.min(v, dd.cutoff));
        setSpot();
      }, { min: 0, max: 90, step: 0.1, editable }));
      add(scalarControl('exponent', () => ({ value: desc().exponent !== undefined ? desc().exponent : 0 }), (v) => {
        desc().exponent = tidy(v);
        setSpot();
      }, { min: 0, max: 128, step: 0.5, editable }));
    }
    if (l.type === 'point' && l.profile) body.append(el('p', { class: 'hint', text: 'Photometric: its candela table (1° steps) shapes the light.' }));
  }
}

// --------------------------------------------------------------------------------------------
// Controls. Each returns {element, sync}: sync() reads the value again (skipped while the user
// holds the control), get() returns {value} or {readOnly: text}.
// --------------------------------------------------------------------------------------------

/** A colour: a picker for its hue (sRGB-shown) and a slider for its largest channel. For
 * reflectances the picker shows the colour itself; for radiances (hdr) the colour at unit
 * maximum, the slider giving the magnitude. */
function colorControl(label, get, set, { hdr = false, editable = true } = {}) {
  const picker = el('input', { type: 'color' });
  const slider = el('input', { type: 'range', min: 0, max: 1, step: 'any' });
  const number = el('input', { type: 'number', min: 0, step: 'any' });
  const readOnly = el('span', { class: 'readonly' });
  const element = el('div', { class: 'row' }, el('label', { text: label }), el('div', { class: 'controls' }, picker, slider, number, readOnly));
  let current = [0, 0, 0];
  let holding = false;
  slider.addEventListener('pointerdown', () => { holding = true; });
  slider.addEventListener('pointerup', () => { holding = false; });
  const magnitude = (c) => Math.max(c[0], c[1], c[2]);
  const emit = (c) => { current = c; set(c.slice()); show(false); };
  const show = (rescale = true) => {
    const m = magnitude(current);
    const unit = hdr ? (m > 0 ? m : 1) : Math.max(1, m);
    if (document.activeElement !== picker) picker.value = rgbToHex(current.map((x) => x / unit));
    // The slider's range follows the value, but not while it is being dragged.
    if (rescale && !holding) slider.max = String(hdr ? Math.max(10, 2 * m) : Math.max(1, m));
    if (!holding) slider.value = String(m);
    if (document.activeElement !== number) number.value = String(tidy(m));
  };
  picker.addEventListener('input', () => {
    const m = magnitude(current);
    const c = hexToRgb(picker.value);
    if (hdr) {
      const cm = magnitude(c);
      emit(cm > 0 ? c.map((x) => x / cm * (m > 0 ? m : 1)) : [0, 0, 0]);
    } else {
      emit(m > 1 ? c.map((x) => x * m) : c);
    }
  });
  const scaleTo = (v) => {
    if (!Number.isFinite(v) || v < 0) return;
    const m = magnitude(current);
    emit(m > 0 ? current.map((x) => x * v / m) : [v, v, v]);
  };
  slider.addEventListener('input', () => scaleTo(Number(slider.value)));
  number.addEventListener('change', () => scaleTo(Number(number.value)));
  const sync = () => {
    if (holding) return;
    const g = get();
    const ro = g.readOnly !== undefined || !editable;
    for (const e of [picker, slider, number]) { e.hidden = g.readOnly !== undefined; e.disabled = ro; }
    readOnly.hidden = g.readOnly === undefined;
    readOnly.textContent = g.readOnly || '';
    if (g.value) { current = g.value.slice(); show(); }
  };
  sync();
  return { element, sync };
}

/** A number on a slider (linear, or logarithmic for shininess) with an input box. */
function scalarControl(label, get, set, { min = 0, max = 1, step = 0.01, log = false, editable = true } = {}) {
  const slider = el('input', { type: 'range', min: 0, max: 1, step: 'any' });
  const number = el('input', { type: 'number', step: 'any', min });
  const readOnly = el('span', { class: 'readonly' });
  const element = el('div', { class: 'row' }, el('label', { text: label }), el('div', { class: 'controls' }, slider, number, readOnly));
  let holding = false;
  slider.addEventListener('pointerdown', () => { holding = true; });
  slider.addEventListener('pointerup', () => { holding = false; });
  // Logarithmic: the slider covers 1..max as log(1 + v).
  const toSlider = (v) => (log ? Math.log1p(Math.max(v, 0)) / Math.log1p(max) : (v - min) / (max - min));
  const fromSlider = (s) => {
    const v = log ? Math.expm1(s * Math.log1p(max)) : min + s * (max - min);
    return log ? Number(v.toPrecision(3)) : Math.round(v / step) * step;
  };
  const show = (v) => {
    if (!holding) slider.value = String(clamp(toSlider(v), 0, 1));
    if (document.activeElement !== number) number.value = String(tidy(v));
  };
  slider.addEventListener('input', () => { const v = fromSlider(Number(slider.value)); set(v); show(v); });
  number.addEventListener('change', () => {
    const v = Number(number.value);
    if (Number.isFinite(v) && v >= min) { set(v); show(v); }
  });
  const sync = () => {
    if (holding) return;
    const g = get();
    const ro = g.readOnly !== undefined || !editable;
    slider.hidden = number.hidden = g.readOnly !== undefined;
    slider.disabled = number.disabled = ro;
    readOnly.hidden = g.readOnly === undefined;
    readOnly.textContent = g.readOnly || '';
    if (typeof g.value === 'number') show(g.value);
  };
  sync();
  return { element, sync };
}

/** Three numbers (a position or direction). */
function vectorControl(label, get, set, { editable = true } = {}) {
  const inputs = [0, 1, 2].map(() => el('input', { type: 'number', step: 'any', class: 'xyz' }));
  const element = el('div', { class: 'row' }, el('label', { text: label }), el('div', { class: 'controls' }, ...inputs));
  inputs.forEach((input) => input.addEventListener('change', () => {
    const v = inputs.map((x) => Number(x.value));
    if (vec.finite(v)) set(v);
  }));
  const sync = () => {
    const g = get();
    inputs.forEach((input, a) => {
      input.disabled = !editable;
      if (document.activeElement !== input && g.value) input.value = String(tidy(g.value[a]));
    });
  };
  sync();
  return { element, sync };
}

function describeValue(v) {
  if (v && typeof v === 'object') {
    if (v.checker) return 'checker texture';
    if (v.image) return `image ${v.image}`;
    if (v.blackbody !== undefined) return `blackbody ${v.blackbody} K`;
    if (v.illuminant) return `illuminant ${v.illuminant}`;
    if (v.spectrum) return 'spectrum';
  }
  return 'not a constant';
}

function describeModelTexture(t) {
  if (t && t.checker) return 'checker texture';
  if (t && t.image !== undefined) return `image texture ${t.image}`;
  return 'textured';
}

function formatColor(c) {
  return c[0] === c[1] && c[1] === c[2] ? String(tidy(c[0])) : '[' + c.map((x) => tidy(x)).join(', ') + ']';
}

function formatRate(x) {
  if (x >= 1e6) return (x / 1e6).toFixed(2) + ' M';
  if (x >= 1e3) return (x / 1e3).toFixed(1) + ' k';
  return x.toFixed(0);
}

function formatSeconds(s) {
  if (typeof s !== 'number' || !Number.isFinite(s)) return '?';
  if (s < 60) return s.toFixed(1) + ' s';
  const m = Math.floor(s / 60);
  return `${m} min ${Math.round(s - 60 * m)} s`;
}

function hasFiles(e) {
  return e.dataTransfer && Array.from(e.dataTransfer.types || []).includes('Files');
}

// ============================================================================================
// Start, and the hooks for tests and scripts
// ============================================================================================

function start() {
  const studio = new Studio();
  const ready = studio.readyState.promise;
  // Tests await it; an unhandled rejection would only be noise in the console.
  ready.catch(() => {});
  window.lumos = {
    ready,
    get model() { return studio.model; },
    get desc() { return studio.desc; },
    /** The preview at the film's size, 8-bit sRGB RGBA, top row first, k = 4 supersampling. */
    async previewPixels() {
      await ready;
      const { width, height } = studio.model.film;
      const r = studio.renderer.renderPixels(width, height, K_PIXELS, studio.view());
      return { width: r.width, height: r.height, data: r.data };
    },
    /** Moves preview light i (an index into model.lights: a point or spot) to p, as dragging it does. */
    setLightPosition(i, p) {
      studio.setLightPosition(i, p);
      studio.refreshPanels();
    },
    /** Renders on the server; resolves with the final event ({spp, …, done: true}). */
    render(integrator = 'path', spp = 64) {
      return studio.renderHook(integrator, spp);
    },
    /** The latest render image, decoded: {width, height, data} RGBA, top row first. */
    renderImage() {
      return studio.renderImage();
    },
    /** Resolves once no edit is waiting to be posted or answered. */
    idle() {
      return studio.idle();
    },
    /** Term toggles [emission, ambient, diffuse, specular] (1 shown, 0 hidden). */
    setTerms(terms) {
      studio.terms = terms.map((t) => (t ? 1 : 0));
      ['term-emission', 'term-ambient', 'term-diffuse', 'term-specular'].forEach((id, i) => { studio.$(id).checked = !!studio.terms[i]; });
      studio.requestDraw();
    },
    studio,
  };
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start); else start();

})();
