// misc3d's WebGL2 scene viewer: the notebook widget's ES module (anywidget) and the script of
// the one-file HTML page (export_scene(scene, "x.html")). No imports, no network.
//
// Lighting is misc3d's phongLighting in view coordinates, viewer at +z (the same formula as
// the software renderer's lighting.rs and the native viewer's scene.wgsl):
//   V = (0,0,1), L = light/|light|, H = (L+V)/|L+V|; a front face (N.V > 0) takes the front
//   colour, a back face the back colour with N = -N; Is = specular |N.H|^exponent,
//   Id = diffuse max(N.L, 0), rgb = min(LI ((ambient + Id + sr Is) C + (1 - sr) Is), 1).
// Normals as misc3d's smooth levels: 0 the face normal, 1 the mean of the three vertex normals
// (flat), >= 2 interpolated vertex normals.
//
// The camera: the scene's vertices arrive in a model space with the 4x4 matrix K that takes
// them to draw_scene's view coordinates (x right, y up, viewer at +z); a drag turns the view
// by R (view = R K p), about the axis perpendicular to the drag, by pi radians per drag over
// the canvas' shorter side. The framing is draw_scene's "standard" one: the plot range
// [lo, hi] widened by 4 % on each side fills the shorter side, times the zoom.

// One source, two programs: the general one (per-vertex colours, materials and normals:
// smooth meshes, the translucent batch, points and lines) and, with UNI defined, the one for
// a flat mesh of one colour (colours and material in uniforms, one varying: on a software
// WebGL, where the per-triangle set-up grows with the varyings, the common case is cheaper).
const VS = `#version 300 es
precision highp float;
layout(location = 0) in vec3 aPos;
#ifndef UNI
layout(location = 1) in vec3 aNrm;
layout(location = 2) in vec4 aCol;
layout(location = 3) in vec4 aCol2;
layout(location = 4) in vec4 aMat;
layout(location = 5) in vec4 aMat2;
out vec3 vNrm;
out vec4 vCol;
out vec4 vCol2;
flat out vec4 vMat;
flat out vec4 vMat2;
out float vPtR;
#endif
uniform mat4 uModel;
uniform mat3 uNrm;
uniform vec4 uFrame;
uniform float uDist;
uniform float uZr;
uniform float uPx;
uniform vec2 uPoint;
out vec3 vView;
void main() {
  vec4 p = uModel * vec4(aPos, 1.0);
  vec3 v = p.xyz / p.w;
  vView = v;
  float w = uDist > 0.0 ? 1.0 / uDist - v.z : 1.0;
  gl_Position = vec4((v.xy - uFrame.zw * w) * uFrame.xy, (-v.z / uZr) * w, w);
#ifndef UNI
  vNrm = uNrm * aNrm;
  vCol = aCol;
  vCol2 = aCol2;
  vMat = aMat;
  vMat2 = aMat2;
  // Points: uPoint = (radius in view units, or -pixels for fixed dots; minimum radius px).
  float r = uPoint.x >= 0.0 ? max(uPoint.x * uPx / w, uPoint.y) : -uPoint.x;
  gl_PointSize = 2.0 * r;
  vPtR = r;
#endif
}`;

const FS = `#version 300 es
precision highp float;
in vec3 vView;
#ifdef UNI
uniform vec4 uCol;
uniform vec4 uCol2;
uniform vec4 uMatA;
uniform vec4 uMatB;
#define C1 uCol
#define C2 uCol2
#define MA uMatA
#define MB uMatB
#else
in vec3 vNrm;
in vec4 vCol;
in vec4 vCol2;
flat in vec4 vMat;
flat in vec4 vMat2;
in float vPtR;
#define C1 vCol
#define C2 vCol2
#define MA vMat
#define MB vMat2
#endif
uniform int uMode;
uniform vec4 uLight;
uniform vec3 uHalf;
uniform vec4 uCue;
uniform vec3 uBg;
out vec4 outColor;
vec3 safeNormalize(vec3 v) { float l = length(v); return l > 0.0 ? v / l : vec3(0.0); }
vec4 cue(vec4 c) {
  if (uCue.x > 0.0) {
    float s = (1.0 + uCue.x * vView.z) / (1.0 + uCue.x * uCue.y);
    return vec4(s * min(c.rgb, vec3(1.0)) + (1.0 - s) * uBg, c.a);
  }
  return c;
}
void main() {
  bool front = gl_FrontFacing;
  vec3 n;
#ifndef UNI
  if (uMode == 2) {
    vec2 d = gl_PointCoord * 2.0 - 1.0;
    float cover = 1.0;
    if (vMat2.w > 0.5) {
      // a round sprite, its rim anti-aliased (alpha to coverage for opaque ones)
      cover = clamp(0.5 + (1.0 - length(d)) * vPtR, 0.0, 1.0);
      if (cover <= 0.0) discard;
    }
    vec4 c = cue(vCol);
    outColor = vec4(c.rgb, c.a * cover);
    return;
  }
  if (uMode == 1) { outColor = vCol; return; }
  if (vMat2.y >= 0.5) {
    n = safeNormalize(vNrm);
    if ((n.z > 0.0) != front) n.z = -n.z;
    if (!front) n = -n;
  } else
#endif
  {
    // smooth 0: the face normal, from the view position's screen derivatives (towards +z).
    n = safeNormalize(cross(dFdx(vView), dFdy(vView)));
    if (n.z < 0.0) n = -n;
  }
  vec4 col = front ? C1 : C2;
  vec3 L = uLight.xyz;
  float Is = MA.z * pow(abs(dot(n, uHalf)), MA.w);
  float Id = MA.y * max(dot(n, L), 0.0);
  float sr = MB.x;
  vec3 rgb = min(uLight.w * ((MA.x + Id + sr * Is) * col.rgb + (1.0 - sr) * Is), vec3(1.0));
  outColor = cue(vec4(rgb, col.a));
}`;

const UNIFORMS = ["uModel", "uNrm", "uFrame", "uDist", "uZr", "uPx", "uPoint", "uMode",
  "uLight", "uHalf", "uCue", "uBg", "uCol", "uCol2", "uMatA", "uMatB"];

function withDefine(src, name) {
  return src.replace("#version 300 es\n", `#version 300 es\n#define ${name} 1\n`);
}

// ---- decoding -----------------------------------------------------------------------------

function b64bytes(s) {
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

async function inflate(bytes) {
  if (typeof DecompressionStream === "undefined") {
    throw new Error("this browser cannot decompress the page's data (no DecompressionStream)");
  }
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

const TYPES = { f32: Float32Array, u32: Uint32Array, u8: Uint8Array };

// uint32 values stored as byte-shuffled differences (mod 2^32): see _html.py.
function undeltaShuffle(bytes) {
  const n = bytes.length / 4;
  const out = new Uint32Array(n);
  const b0 = bytes.subarray(0, n), b1 = bytes.subarray(n, 2 * n);
  const b2 = bytes.subarray(2 * n, 3 * n), b3 = bytes.subarray(3 * n, 4 * n);
  let acc = 0;
  for (let i = 0; i < n; i++) {
    acc = (acc + (b0[i] | (b1[i] << 8) | (b2[i] << 16) | (b3[i] << 24))) >>> 0;
    out[i] = acc;
  }
  return out;
}

// A buffer of the scene: a DataView/ArrayBuffer (widget), or {b64, z, dtype} (page).
async function toTyped(x, dtype) {
  if (x === null || x === undefined) return null;
  const T = TYPES[dtype];
  let bytes;
  if (x instanceof DataView) bytes = new Uint8Array(x.buffer, x.byteOffset, x.byteLength);
  else if (x instanceof ArrayBuffer) bytes = new Uint8Array(x);
  else if (ArrayBuffer.isView(x)) bytes = new Uint8Array(x.buffer, x.byteOffset, x.byteLength);
  else if (typeof x === "object" && typeof x.b64 === "string") {
    bytes = null;
    if (typeof fetch !== "undefined") {
      // the browser's own base64 decoder (much faster than atob for megabytes)
      try {
        const r = await fetch("data:application/octet-stream;base64," + x.b64);
        bytes = new Uint8Array(await r.arrayBuffer());
      } catch (err) { bytes = null; }
    }
    if (!bytes) bytes = b64bytes(x.b64);
    if (x.z) bytes = await inflate(bytes);
    if (x.f === "ds4") return undeltaShuffle(bytes);
  } else throw new Error("misc3d: a scene buffer has an unknown form");
  if (bytes.byteOffset % T.BYTES_PER_ELEMENT !== 0) bytes = bytes.slice();
  return new T(bytes.buffer, bytes.byteOffset, bytes.byteLength / T.BYTES_PER_ELEMENT);
}

export async function decodeScene(spec) {
  const meshes = [];
  for (const m of spec.meshes || []) {
    meshes.push({
      ...m,
      positions: await toTyped(m.positions, "f32"),
      indices: await toTyped(m.indices, "u32"),
      normals: await toTyped(m.normals, "f32"),
      colors: await toTyped(m.colors, "u8"),
      colors2: await toTyped(m.colors2, "u8"),
    });
  }
  const points = [];
  for (const p of spec.points || []) {
    points.push({
      ...p,
      positions: await toTyped(p.positions, "f32"),
      colors: await toTyped(p.colors, "u8"),
    });
  }
  return { ...spec, meshes, points };
}

// ---- small matrix helpers (row-major 3x3 / 4x4 in plain arrays) ---------------------------

function mul3(a, b) {
  const c = new Array(9).fill(0);
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++)
      for (let k = 0; k < 3; k++) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

function rot3(axis, ang) {
  const [x, y, z] = axis;
  const c = Math.cos(ang), s = Math.sin(ang), t = 1 - c;
  return [
    t * x * x + c, t * x * y - s * z, t * x * z + s * y,
    t * x * y + s * z, t * y * y + c, t * y * z - s * x,
    t * x * z - s * y, t * y * z + s * x, t * z * z + c,
  ];
}

function inv3(m) {
  const [a, b, c, d, e, f, g, h, i] = m;
  const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * B + c * C;
  const r = 1 / det;
  return [
    A * r, -(b * i - c * h) * r, (b * f - c * e) * r,
    B * r, (a * i - c * g) * r, -(a * f - c * d) * r,
    C * r, -(a * h - b * g) * r, (a * e - b * d) * r,
  ];
}

function orthonormalize(R) {
  // Gram-Schmidt on the rows, so many small turns do not drift.
  const r0 = R.slice(0, 3), r1 = R.slice(3, 6);
  const n0 = Math.hypot(...r0);
  const a = r0.map((v) => v / n0);
  const d = a[0] * r1[0] + a[1] * r1[1] + a[2] * r1[2];
  const b1 = r1.map((v, k) => v - d * a[k]);
  const n1 = Math.hypot(...b1);
  const b = b1.map((v) => v / n1);
  const c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  return [...a, ...b, ...c];
}

const IDENTITY3 = [1, 0, 0, 0, 1, 0, 0, 0, 1];

// Whether WebGL2 runs on the CPU (SwiftShader, llvmpipe, softpipe).
function softwareRenderer(gl) {
  try {
    const ext = gl.getExtension("WEBGL_debug_renderer_info");
    const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch (err) {
    return false;
  }
}

// ---- the viewer ---------------------------------------------------------------------------

export class Viewer {
  constructor(el, opts = {}) {
    this.el = el;
    this.opts = opts;
    this.messages = [];
    this.frames = 0;
    this.firstFrameMs = null;
    this.R = IDENTITY3.slice();
    this.zoom = 1;
    this.pan = [0, 0];
    this.maxBufferBytes = opts.maxBufferBytes || globalThis.MISC3D_MAX_BUFFER_BYTES || 2 ** 30;
    const box = document.createElement("div");
    box.className = "misc3d-box";
    box.style.cssText =
      "position:relative;width:100%;height:" + (opts.height || 400) + "px;overflow:hidden;" +
      "touch-action:none;user-select:none;";
    if (opts.fill) box.style.height = "100%";
    const canvas = document.createElement("canvas");
    canvas.className = "misc3d-canvas";
    canvas.style.cssText = "position:absolute;left:0;top:0;width:100%;height:100%;display:block;";
    const overlay = document.createElement("canvas");
    overlay.className = "misc3d-labels";
    overlay.style.cssText =
      "position:absolute;left:0;top:0;width:100%;height:100%;pointer-events:none;";
    const msg = document.createElement("div");
    msg.className = "misc3d-message";
    msg.style.cssText =
      "position:absolute;left:4px;top:4px;right:4px;font:13px sans-serif;color:#a00;" +
      "white-space:pre-wrap;pointer-events:none;";
    box.append(canvas, overlay, msg);
    el.appendChild(box);
    this.box = box;
    this.canvas = canvas;
    this.overlay = overlay;
    this.msgEl = msg;
    canvas.misc3d = this;
    (globalThis.misc3dViewers = globalThis.misc3dViewers || []).push(this);
    // Drawn into a 4x multisampled framebuffer and resolved into the canvas, except on a
    // software WebGL (SwiftShader, llvmpipe) for canvases over 0.6 megapixels, where the
    // samples double the frame time.
    // (alpha: the resolve needs the canvas' format to be the samples' RGBA8; every pixel is
    // drawn opaque)
    const gl = canvas.getContext("webgl2", {
      antialias: false,
      alpha: true,
      preserveDrawingBuffer: true,
      ...(globalThis.MISC3D_GL_OPTIONS || {}),
    });
    this.gl = gl;
    if (!gl) {
      this.error("misc3d: this browser has no WebGL2, so the scene cannot be drawn here.");
      if (opts.fallbackPng) this.showFallback(opts.fallbackPng);
      return;
    }
    this.t_ctx = performance.now();
    this.software = softwareRenderer(gl);
    this.msaa = null;
    const mk = (vs, fs) => {
      const p = this.program(vs, fs);
      const u = {};
      for (const n of UNIFORMS) u[n] = gl.getUniformLocation(p, n);
      return { p, u };
    };
    this.gen = mk(VS, FS);
    this.uni = mk(withDefine(VS, "UNI"), withDefine(FS, "UNI"));
    this.prog = this.gen.p;
    this.u = this.gen.u;
    this.t_prog = performance.now();
    this.items = [];
    this.batch = null;
    this.pointSets = [];
    this.lines = [];
    this.scene = null;
    this.input();
    this.resizeObs = new ResizeObserver(() => this.resize());
    this.resizeObs.observe(box);
    canvas.addEventListener("webglcontextlost", (e) => {
      e.preventDefault();
      this.error("misc3d: the browser lost the WebGL context (out of GPU memory?)");
    });
    this.resize();
  }

  error(text) {
    this.messages.push(text);
    this.msgEl.textContent = this.messages.join("\n");
    if (typeof console !== "undefined") console.warn(text);
  }

  showFallback(png) {
    const img = document.createElement("img");
    img.src = "data:image/png;base64," + png;
    img.style.cssText = "max-width:100%;max-height:100%;";
    this.box.appendChild(img);
  }

  program(vs, fs) {
    const gl = this.gl;
    const mk = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, mk(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, mk(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return p;
  }

  // Uploads a typed array; null (and a message) where it is over the limit or fails.
  upload(target, data, what) {
    const gl = this.gl;
    if (data.byteLength > this.maxBufferBytes) {
      this.error(`misc3d: ${what} needs ${data.byteLength} bytes, more than this browser's ` +
        `buffer limit (${this.maxBufferBytes} bytes); it is left out.`);
      return null;
    }
    const b = gl.createBuffer();
    gl.bindBuffer(target, b);
    gl.bufferData(target, data, gl.STATIC_DRAW);
    const err = gl.getError();
    if (err !== gl.NO_ERROR) {
      gl.deleteBuffer(b);
      this.error(`misc3d: the browser could not store ${what} (${data.byteLength} bytes, ` +
        `WebGL error ${err}); it is left out.`);
      return null;
    }
    return b;
  }

  setScene(scene) {
    this.scene = scene;
    this.R = IDENTITY3.slice();
    this.zoom = 1;
    this.pan = [0, 0];
    this.clearItems();
    this.addItems(scene.meshes, scene.points);
  }

  clearItems() {
    const gl = this.gl;
    for (const it of [...this.items, ...this.pointSets, ...this.lines]) {
      for (const b of it.buffers || []) gl.deleteBuffer(b);
      if (it.vao) gl.deleteVertexArray(it.vao);
    }
    if (this.batch) {
      for (const b of this.batch.buffers) gl.deleteBuffer(b);
      gl.deleteVertexArray(this.batch.vao);
    }
    this.items = [];
    this.pointSets = [];
    this.lines = [];
    this.batch = null;
    this.translucent = [];
  }

  // Adds meshes and point sets (decoded) to the scene drawn.
  addItems(meshes, points) {
    if (!this.gl) return;
    const gl = this.gl;
    let drawn = 0;
    this.translucent = this.translucent || [];
    meshes.forEach((m, i) => {
      const what = `mesh ${m.index !== undefined ? m.index : i}`;
      const nv = m.positions.length / 3;
      if (nv === 0 || (m.indices && m.indices.length === 0)) return;
      if (m.translucent && m.fill) {
        this.translucent.push(m);
        drawn++;
        return;
      }
      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      const buffers = [];
      const pb = this.upload(gl.ARRAY_BUFFER, m.positions, what + "'s vertices");
      if (!pb) { gl.bindVertexArray(null); return; }
      buffers.push(pb);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
      let ok = true;
      let ib = null;
      if (m.indices) {
        ib = this.upload(gl.ELEMENT_ARRAY_BUFFER, m.indices, what + "'s triangles");
        if (!ib) ok = false; else buffers.push(ib);
      }
      const attr = (loc, data, size, type, norm, label) => {
        const b = this.upload(gl.ARRAY_BUFFER, data, what + label);
        if (!b) { ok = false; return; }
        buffers.push(b);
        gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, size, type, norm, 0, 0);
      };
      if (m.normals) attr(1, m.normals, 3, gl.FLOAT, false, "'s normals");
      if (m.colors) attr(2, m.colors, 4, gl.UNSIGNED_BYTE, true, "'s colours");
      if (m.colors2) attr(3, m.colors2, 4, gl.UNSIGNED_BYTE, true, "'s back colours");
      else if (m.colors) {
        gl.enableVertexAttribArray(3);
        gl.vertexAttribPointer(3, 4, gl.UNSIGNED_BYTE, true, 0, 0);
      }
      gl.bindVertexArray(null);
      if (!ok) { for (const b of buffers) gl.deleteBuffer(b); gl.deleteVertexArray(vao); return; }
      const count = m.indices ? m.indices.length : nv;
      const lean = !m.colors && !m.colors2 && !m.normals && m.smooth_mode === 0;
      const item = { m, vao, buffers, count, indexed: !!m.indices, lean };
      if (m.fill) this.items.push(item);
      if (!m.fill || m.col_mesh) this.lines.push(this.wire(m, what));
      drawn++;
    });
    this.buildBatch();
    points.forEach((p, i) => {
      const n = p.positions.length / 3;
      if (n === 0) return;
      const what = `point set ${p.index !== undefined ? p.index : i}`;
      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      const pb = this.upload(gl.ARRAY_BUFFER, p.positions, what);
      if (!pb) { gl.bindVertexArray(null); return; }
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
      const buffers = [pb];
      if (p.colors) {
        const cb = this.upload(gl.ARRAY_BUFFER, p.colors, what + "'s colours");
        if (cb) {
          buffers.push(cb);
          gl.enableVertexAttribArray(2);
          gl.vertexAttribPointer(2, 4, gl.UNSIGNED_BYTE, true, 0, 0);
        }
      }
      let ib = null;
      if (p.translucent) {
        ib = gl.createBuffer();
        buffers.push(ib);
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
        gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, n * 4, gl.DYNAMIC_DRAW);
      }
      gl.bindVertexArray(null);
      this.pointSets.push({ p, vao, buffers, count: n, ib, sortedFor: null });
      drawn++;
    });
    if (drawn === 0 && meshes.length + points.length > 0) {
      this.error("misc3d: nothing in this scene could be drawn (see the messages above).");
    }
    this.draw();
  }

  // The wire frame of a mesh (fill = false, or a col_mesh border): lines along every edge.
  wire(m, what) {
    const gl = this.gl;
    const nt = m.indices ? m.indices.length / 3 : m.positions.length / 9;
    const idx = new Uint32Array(nt * 6);
    for (let t = 0; t < nt; t++) {
      const a = m.indices ? m.indices[3 * t] : 3 * t;
      const b = m.indices ? m.indices[3 * t + 1] : 3 * t + 1;
      const c = m.indices ? m.indices[3 * t + 2] : 3 * t + 2;
      idx.set([a, b, b, c, c, a], 6 * t);
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const pb = this.upload(gl.ARRAY_BUFFER, m.positions, what + "'s vertices");
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    const ib = this.upload(gl.ELEMENT_ARRAY_BUFFER, idx, what + "'s edges");
    gl.bindVertexArray(null);
    return { m, vao, buffers: [pb, ib].filter(Boolean), count: pb && ib ? idx.length : 0 };
  }

  // All translucent meshes in one buffer set, their triangles sorted back to front each frame.
  buildBatch() {
    const gl = this.gl;
    if (this.batch) {
      for (const b of this.batch.buffers) gl.deleteBuffer(b);
      gl.deleteVertexArray(this.batch.vao);
      this.batch = null;
    }
    const ms = this.translucent;
    if (!ms.length) return;
    let nv = 0, nt = 0;
    for (const m of ms) {
      nv += m.positions.length / 3;
      nt += m.indices ? m.indices.length / 3 : m.positions.length / 9;
    }
    const pos = new Float32Array(nv * 3), nrm = new Float32Array(nv * 3);
    const col = new Uint8Array(nv * 4), col2 = new Uint8Array(nv * 4);
    const mat = new Float32Array(nv * 4), mat2 = new Float32Array(nv * 4);
    const tri = new Uint32Array(nt * 3), cen = new Float32Array(nt * 3);
    let v0 = 0, t0 = 0;
    for (const m of ms) {
      const n = m.positions.length / 3;
      pos.set(m.positions, 3 * v0);
      if (m.normals) nrm.set(m.normals, 3 * v0);
      const fillc = (dst, src, one) => {
        if (src) dst.set(src, 4 * v0);
        else for (let k = 0; k < n; k++) dst.set(one, 4 * (v0 + k));
      };
      const c8 = m.color.map((x) => Math.round(255 * x));
      const c28 = (m.color2 || m.color).map((x) => Math.round(255 * x));
      fillc(col, m.colors, c8);
      fillc(col2, m.colors2 || m.colors, c28);
      for (let k = 0; k < n; k++) {
        mat.set(m.material.slice(0, 4), 4 * (v0 + k));
        mat2.set([m.material[4], m.smooth_mode, 0, 0], 4 * (v0 + k));
      }
      const mt = m.indices ? m.indices.length / 3 : n / 3;
      for (let t = 0; t < mt; t++) {
        for (let k = 0; k < 3; k++) {
          const vi = m.indices ? m.indices[3 * t + k] : 3 * t + k;
          tri[3 * (t0 + t) + k] = v0 + vi;
        }
      }
      v0 += n;
      t0 += mt;
    }
    for (let t = 0; t < nt; t++) {
      for (let d = 0; d < 3; d++) {
        cen[3 * t + d] = (pos[3 * tri[3 * t] + d] + pos[3 * tri[3 * t + 1] + d] +
          pos[3 * tri[3 * t + 2] + d]) / 3;
      }
    }
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const buffers = [];
    let ok = true;
    const attr = (loc, data, size, type, norm, label) => {
      const b = this.upload(gl.ARRAY_BUFFER, data, "the translucent meshes' " + label);
      if (!b) { ok = false; return; }
      buffers.push(b);
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, size, type, norm, 0, 0);
    };
    attr(0, pos, 3, gl.FLOAT, false, "vertices");
    attr(1, nrm, 3, gl.FLOAT, false, "normals");
    attr(2, col, 4, gl.UNSIGNED_BYTE, true, "colours");
    attr(3, col2, 4, gl.UNSIGNED_BYTE, true, "back colours");
    attr(4, mat, 4, gl.FLOAT, false, "materials");
    attr(5, mat2, 4, gl.FLOAT, false, "materials");
    const ib = this.upload(gl.ELEMENT_ARRAY_BUFFER, tri, "the translucent meshes' triangles");
    if (ib) buffers.push(ib); else ok = false;
    gl.bindVertexArray(null);
    if (!ok) {
      for (const b of buffers) gl.deleteBuffer(b);
      gl.deleteVertexArray(vao);
      return;
    }
    this.batch = {
      vao, buffers, ib, tri, cen, nt, order: new Uint32Array(nt * 3),
      keys: new Float64Array(nt), sortedFor: null,
    };
  }

  // ---- camera ---------------------------------------------------------------------------

  // The full view matrix (R K) as a row-major 4x4, and its linear part.
  viewMatrix() {
    const K = this.scene.view.matrix; // row-major 4x4
    const M = new Array(16).fill(0);
    for (let i = 0; i < 3; i++) {
      for (let j = 0; j < 4; j++) {
        let s = 0;
        for (let k = 0; k < 3; k++) s += this.R[3 * i + k] * K[4 * k + j];
        M[4 * i + j] = s;
      }
    }
    M[12] = K[12]; M[13] = K[13]; M[14] = K[14]; M[15] = K[15];
    return M;
  }

  framing() {
    const [lo, hi] = this.scene.view.range;
    const e = 0.04 * (hi - lo);
    const ulo = lo - e, uhi = hi + e;
    const w = this.canvas.width, h = this.canvas.height;
    const side = Math.min(w, h);
    const s = (side / (uhi - ulo)) * this.zoom; // device px per plot unit
    const mid = (ulo + uhi) / 2;
    return { s, w, h, midx: mid - this.pan[0], midy: mid - this.pan[1] };
  }

  resize() {
    const dpr = globalThis.devicePixelRatio || 1;
    const r = this.box.getBoundingClientRect();
    const w = Math.max(1, Math.round(r.width * dpr)), h = Math.max(1, Math.round(r.height * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
      this.overlay.width = w;
      this.overlay.height = h;
    }
    if (this.gl) this.targets(w, h);
    this.draw();
  }

  // The multisampled colour and depth buffers for a w x h canvas (or none: see above).
  targets(w, h) {
    const gl = this.gl;
    const force = globalThis.MISC3D_MSAA; // true / false overrides the choice (measurements)
    const on = force === undefined ? !(this.software && w * h > 600000) : !!force;
    const samples = on ? Math.min(4, gl.getParameter(gl.MAX_SAMPLES) || 0) : 0;
    const m = this.msaa;
    if (m && m.w === w && m.h === h && m.samples === samples) return;
    if (m) {
      gl.deleteFramebuffer(m.fb);
      gl.deleteRenderbuffer(m.color);
      gl.deleteRenderbuffer(m.depth);
      this.msaa = null;
    }
    if (!samples) return;
    const fb = gl.createFramebuffer();
    const color = gl.createRenderbuffer(), depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, color);
    gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.RGBA8, w, h);
    gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
    gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples, gl.DEPTH_COMPONENT24, w, h);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.RENDERBUFFER, color);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
    const ok = gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    if (!ok) {
      gl.deleteFramebuffer(fb);
      gl.deleteRenderbuffer(color);
      gl.deleteRenderbuffer(depth);
      return;
    }
    this.msaa = { fb, color, depth, w, h, samples };
  }

  turn(dx, dy) {
    // dx, dy: CSS pixels of a drag (y down).
    const len = Math.hypot(dx, dy);
    if (len === 0) return;
    const r = this.box.getBoundingClientRect();
    const side = Math.max(1, Math.min(r.width, r.height));
    const ang = (Math.PI * len) / side;
    this.R = orthonormalize(mul3(rot3([dy / len, dx / len, 0], ang), this.R));
    this.draw();
  }

  input() {
    const c = this.canvas;
    const pts = new Map();
    let last = null;
    const css = () => this.box.getBoundingClientRect();
    c.addEventListener("contextmenu", (e) => e.preventDefault());
    const pinch = () => {
      const [a, b] = [...pts.values()];
      return { dist: Math.hypot(a.x - b.x, a.y - b.y), cx: (a.x + b.x) / 2, cy: (a.y + b.y) / 2 };
    };
    c.addEventListener("pointerdown", (e) => {
      try { c.setPointerCapture(e.pointerId); } catch (err) { /* synthetic pointers */ }
      pts.set(e.pointerId, { x: e.clientX, y: e.clientY, button: e.button, shift: e.shiftKey });
      last = pts.size === 2 ? pinch() : null;
    });
    const up = (e) => { pts.delete(e.pointerId); last = null; };
    c.addEventListener("pointerup", up);
    c.addEventListener("pointercancel", up);
    c.addEventListener("pointermove", (e) => {
      const p = pts.get(e.pointerId);
      if (!p || !this.scene) return;
      const dx = e.clientX - p.x, dy = e.clientY - p.y;
      if (pts.size === 1) {
        p.x = e.clientX; p.y = e.clientY;
        if (p.button === 2 || p.button === 1 || p.shift) this.panBy(dx, dy);
        else this.turn(dx, dy);
      } else if (pts.size === 2) {
        p.x = e.clientX; p.y = e.clientY;
        const now = pinch();
        if (last) {
          if (last.dist > 0) this.zoomBy(now.dist / last.dist);
          this.panBy(now.cx - last.cx, now.cy - last.cy);
        }
        last = now;
      }
    });
    c.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.zoomBy(Math.exp(-e.deltaY * 0.0015));
    }, { passive: false });
    c.addEventListener("dblclick", () => this.reset());
    this._css = css;
  }

  panBy(dx, dy) {
    const f = this.framing();
    const dpr = globalThis.devicePixelRatio || 1;
    this.pan[0] += (dx * dpr) / f.s;
    this.pan[1] -= (dy * dpr) / f.s;
    this.draw();
  }

  zoomBy(k) {
    this.zoom = Math.min(100, Math.max(0.01, this.zoom * k));
    this.draw();
  }

  reset() {
    this.R = IDENTITY3.slice();
    this.zoom = 1;
    this.pan = [0, 0];
    this.draw();
  }

  // ---- drawing --------------------------------------------------------------------------

  draw() {
    if (!this.gl || !this.scene) return;
    if (this._pending) return;
    this._pending = true;
    const run = () => { this._pending = false; this.drawNow(); };
    if (typeof requestAnimationFrame === "undefined" || document.hidden) run();
    else requestAnimationFrame(run);
  }

  drawNow() {
    const gl = this.gl, u = this.u, sc = this.scene;
    if (!gl || !sc) return;
    const t0 = performance.now();
    const bg = sc.background;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.msaa ? this.msaa.fb : null);
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(bg[0], bg[1], bg[2], 1);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    const M = this.viewMatrix();
    // GL wants column-major.
    const colMajor = new Float32Array(16);
    for (let i = 0; i < 4; i++) for (let j = 0; j < 4; j++) colMajor[4 * j + i] = M[4 * i + j];
    const K = sc.view.matrix;
    const KL = [K[0], K[1], K[2], K[4], K[5], K[6], K[8], K[9], K[10]];
    const KLi = inv3(KL);
    // normal matrix: R K^-T
    const KLit = [KLi[0], KLi[3], KLi[6], KLi[1], KLi[4], KLi[7], KLi[2], KLi[5], KLi[8]];
    const N = mul3(this.R, KLit);
    const nm = new Float32Array([N[0], N[3], N[6], N[1], N[4], N[7], N[2], N[5], N[8]]);
    const f = this.framing();
    const L = sc.light;
    const ln = Math.hypot(L[0], L[1], L[2]);
    const l = [L[0] / ln, L[1] / ln, L[2] / ln];
    const hv = [l[0], l[1], l[2] + 1];
    const hn = Math.hypot(...hv) || 1;
    // Depth cueing towards the background, relative to the nearest box corner.
    let maxz = -Infinity;
    for (const c of sc.box_corners) {
      const z = M[8] * c[0] + M[9] * c[1] + M[10] * c[2] + M[11];
      maxz = Math.max(maxz, z);
    }
    const common = (pr) => {
      const v = pr.u;
      gl.useProgram(pr.p);
      gl.uniformMatrix4fv(v.uModel, false, colMajor);
      gl.uniformMatrix3fv(v.uNrm, false, nm);
      gl.uniform4f(v.uFrame, (2 * f.s) / f.w, (2 * f.s) / f.h, f.midx, f.midy);
      gl.uniform1f(v.uDist, sc.view.distance);
      gl.uniform1f(v.uZr, sc.view.zr);
      gl.uniform1f(v.uPx, f.s);
      gl.uniform4f(v.uLight, l[0], l[1], l[2], L[3]);
      gl.uniform3f(v.uHalf, hv[0] / hn, hv[1] / hn, hv[2] / hn);
      gl.uniform4f(v.uCue, sc.depth || 0, maxz, 0, 0);
      gl.uniform3f(v.uBg, bg[0], bg[1], bg[2]);
      gl.uniform1i(v.uMode, 0);
    };
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LEQUAL);
    gl.depthMask(true);
    gl.disable(gl.BLEND);
    gl.disable(gl.CULL_FACE);
    // Opaque filled meshes: flat ones of one colour with the lean program, then the others.
    gl.enable(gl.POLYGON_OFFSET_FILL);
    gl.polygonOffset(1, 1);
    const lean = this.items.filter((it) => it.lean);
    if (lean.length) {
      common(this.uni);
      for (const it of lean) this.drawMesh(it, this.uni.u);
    }
    common(this.gen);
    for (const it of this.items) if (!it.lean) this.drawMesh(it, u);
    gl.disable(gl.POLYGON_OFFSET_FILL);
    // Wire frames and borders.
    gl.uniform1i(u.uMode, 1);
    for (const w of this.lines) {
      if (!w.count) continue;
      gl.bindVertexArray(w.vao);
      gl.vertexAttrib4fv(2, w.m.col_mesh || w.m.color);
      gl.drawElements(gl.LINES, w.count, gl.UNSIGNED_INT, 0);
    }
    if (sc.bbox) this.drawBox(M, f);
    // Points (opaque, then translucent ones sorted back to front).
    gl.uniform1i(u.uMode, 2);
    const lw = Math.max(1, Math.min(f.w, f.h) / 600);
    const opaquePts = this.pointSets.filter((s) => !s.p.translucent);
    const clearPts = this.pointSets.filter((s) => s.p.translucent);
    gl.enable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    gl.colorMask(true, true, true, false); // the rims' alpha makes coverage, the canvas stays opaque
    for (const s of opaquePts) this.drawPoints(s, M, lw);
    gl.colorMask(true, true, true, true);
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    // Translucent triangles.
    gl.enable(gl.BLEND);
    gl.blendFuncSeparate(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.depthMask(false);
    if (this.batch) {
      gl.uniform1i(u.uMode, 0);
      this.sortBatch(M);
      gl.bindVertexArray(this.batch.vao);
      gl.drawElements(gl.TRIANGLES, this.batch.nt * 3, gl.UNSIGNED_INT, 0);
    }
    gl.uniform1i(u.uMode, 2);
    for (const s of clearPts) this.drawPoints(s, M, lw);
    gl.depthMask(true);
    gl.disable(gl.BLEND);
    gl.bindVertexArray(null);
    if (this.msaa) {
      const { w, h } = this.msaa;
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.msaa.fb);
      gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
      gl.blitFramebuffer(0, 0, w, h, 0, 0, w, h, gl.COLOR_BUFFER_BIT, gl.NEAREST);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    }
    this.drawLabels(M, f);
    this.frames++;
    this.lastFrameMs = performance.now() - t0;
    if (this.opts.onSettled) {
      clearTimeout(this._settle);
      this._settle = setTimeout(() => this.opts.onSettled(this), 400);
    }
    if (this.firstFrameMs === null) {
      const px = new Uint8Array(4);
      const tr = performance.now();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); // waits for the frame
      this.firstFrameMs = performance.now();
      if (this.timings) {
        this.timings.drawStart = t0;
        this.timings.drawIssued = tr;
        this.timings.firstFrame = this.firstFrameMs;
      }
      if (this.opts.onFirstFrame) this.opts.onFirstFrame(this);
    }
  }

  drawMesh(it, u) {
    const gl = this.gl, m = it.m;
    gl.bindVertexArray(it.vao);
    if (it.lean) {
      gl.uniform4fv(u.uCol, m.color);
      gl.uniform4fv(u.uCol2, m.color2 || m.color);
      gl.uniform4fv(u.uMatA, m.material.slice(0, 4));
      gl.uniform4f(u.uMatB, m.material[4], 0, 0, 0);
      if (it.indexed) gl.drawElements(gl.TRIANGLES, it.count, gl.UNSIGNED_INT, 0);
      else gl.drawArrays(gl.TRIANGLES, 0, it.count);
      return;
    }
    if (!m.colors) {
      gl.vertexAttrib4fv(2, m.color);
      gl.vertexAttrib4fv(3, m.color2 || m.color);
    }
    if (!m.normals) gl.vertexAttrib3f(1, 0, 0, 1);
    gl.vertexAttrib4fv(4, m.material.slice(0, 4));
    gl.vertexAttrib4f(5, m.material[4], m.smooth_mode, 0, 0);
    if (it.indexed) gl.drawElements(gl.TRIANGLES, it.count, gl.UNSIGNED_INT, 0);
    else gl.drawArrays(gl.TRIANGLES, 0, it.count);
  }

  drawPoints(s, M, lw) {
    const gl = this.gl, p = s.p;
    gl.bindVertexArray(s.vao);
    if (!p.colors) gl.vertexAttrib4fv(2, p.color);
    gl.vertexAttrib4f(5, 0, 0, 0, p.sprites ? 1 : 0);
    if (p.sprites) gl.uniform2f(this.u.uPoint, p.radius_view, 0.5 * lw);
    else gl.uniform2f(this.u.uPoint, -1.5 * lw, 0);
    if (s.ib) {
      const key = M.join(",");
      if (s.sortedFor !== key) {
        const pos = p.positions, n = s.count;
        const keys = new Float64Array(n);
        let zmin = Infinity, zmax = -Infinity;
        const zs = new Float64Array(n);
        for (let i = 0; i < n; i++) {
          const z = M[8] * pos[3 * i] + M[9] * pos[3 * i + 1] + M[10] * pos[3 * i + 2];
          zs[i] = z; zmin = Math.min(zmin, z); zmax = Math.max(zmax, z);
        }
        const span = zmax - zmin || 1;
        for (let i = 0; i < n; i++) keys[i] = Math.floor(((zs[i] - zmin) / span) * 2 ** 30) * 2 ** 22 + i;
        keys.sort();
        const order = new Uint32Array(n);
        for (let i = 0; i < n; i++) order[i] = keys[i] % 2 ** 22;
        gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, s.ib);
        gl.bufferSubData(gl.ELEMENT_ARRAY_BUFFER, 0, order);
        s.sortedFor = key;
      }
      gl.drawElements(gl.POINTS, s.count, gl.UNSIGNED_INT, 0);
    } else gl.drawArrays(gl.POINTS, 0, s.count);
  }

  // Sorts the translucent triangles by their centroids' view depth, farthest first.
  sortBatch(M) {
    const b = this.batch;
    const key = M.join(",");
    if (b.sortedFor === key) return;
    const cen = b.cen, nt = b.nt, keys = b.keys;
    let zmin = Infinity, zmax = -Infinity;
    const zs = new Float64Array(nt);
    const m8 = M[8], m9 = M[9], m10 = M[10];
    for (let t = 0; t < nt; t++) {
      const z = m8 * cen[3 * t] + m9 * cen[3 * t + 1] + m10 * cen[3 * t + 2];
      zs[t] = z;
      if (z < zmin) zmin = z;
      if (z > zmax) zmax = z;
    }
    const span = zmax - zmin || 1;
    const SH = 2 ** 22;
    if (nt < SH) {
      for (let t = 0; t < nt; t++) keys[t] = Math.floor(((zs[t] - zmin) / span) * 2 ** 30) * SH + t;
      keys.sort();
      for (let t = 0; t < nt; t++) {
        const s = keys[t] % SH;
        b.order[3 * t] = b.tri[3 * s];
        b.order[3 * t + 1] = b.tri[3 * s + 1];
        b.order[3 * t + 2] = b.tri[3 * s + 2];
      }
    } else {
      const idx = new Uint32Array(nt);
      for (let t = 0; t < nt; t++) idx[t] = t;
      idx.sort((a, c) => zs[a] - zs[c]);
      for (let t = 0; t < nt; t++) {
        const s = idx[t];
        b.order[3 * t] = b.tri[3 * s];
        b.order[3 * t + 1] = b.tri[3 * s + 1];
        b.order[3 * t + 2] = b.tri[3 * s + 2];
      }
    }
    const gl = this.gl;
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, b.ib);
    gl.bufferSubData(gl.ELEMENT_ARRAY_BUFFER, 0, b.order);
    b.sortedFor = key;
  }

  // Screen position (device px) of a model-space point.
  project(M, f, p) {
    const v = [0, 1, 2].map((i) => M[4 * i] * p[0] + M[4 * i + 1] * p[1] + M[4 * i + 2] * p[2] + M[4 * i + 3]);
    const d = this.scene.view.distance;
    const w = d > 0 ? 1 / d - v[2] : 1;
    return [f.w / 2 + f.s * (v[0] / w - f.midx), f.h / 2 - f.s * (v[1] / w - f.midy), v[2]];
  }

  // The box's 12 edges, and for each axis the ticks along the edge farthest out on screen.
  boxEdges(M, f) {
    const b = this.scene.bbox;
    const corner = (i, j, k) => [b.box[0][i], b.box[1][j], b.box[2][k]];
    const edges = [];
    for (let axis = 0; axis < 3; axis++) {
      for (let a = 0; a < 2; a++) {
        for (let c = 0; c < 2; c++) {
          const ix = (s) => (axis === 0 ? [s, a, c] : axis === 1 ? [a, s, c] : [a, c, s]);
          edges.push({ axis, p0: corner(...ix(0)), p1: corner(...ix(1)) });
        }
      }
    }
    const ctr = this.project(M, f, [0, 1, 2].map((k) => (b.box[k][0] + b.box[k][1]) / 2));
    for (const e of edges) {
      const q0 = this.project(M, f, e.p0), q1 = this.project(M, f, e.p1);
      e.mid = [(q0[0] + q1[0]) / 2, (q0[1] + q1[1]) / 2];
      e.out = [e.mid[0] - ctr[0], e.mid[1] - ctr[1]];
      e.score = Math.hypot(...e.out) + 0.01 * (q0[2] + q1[2]);
    }
    return edges;
  }

  drawBox(M, f) {
    const gl = this.gl, b = this.scene.bbox;
    const edges = this.boxEdges(M, f);
    const seg = [];
    for (const e of edges) seg.push(...e.p0, ...e.p1);
    // tick marks: 3% of the box's screen size, outwards.
    const chosen = [0, 1, 2].map((axis) => edges.filter((e) => e.axis === axis)
      .reduce((x, y) => (y.score > x.score ? y : x)));
    this.tickEdges = chosen;
    for (const e of chosen) {
      const ticks = b.ticks[e.axis];
      for (const t of ticks) {
        const p = e.p0.slice();
        p[e.axis] = t[0];
        const q = p.slice();
        // outwards in model space: away from the box centre on the two other axes.
        for (let k = 0; k < 3; k++) {
          if (k === e.axis) continue;
          const c = (b.box[k][0] + b.box[k][1]) / 2;
          q[k] = p[k] + 0.04 * (p[k] - c);
        }
        seg.push(...p, ...q);
      }
    }
    const data = new Float32Array(seg);
    if (!this.boxVao) {
      this.boxVao = gl.createVertexArray();
      this.boxBuf = gl.createBuffer();
      gl.bindVertexArray(this.boxVao);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.boxBuf);
      gl.enableVertexAttribArray(0);
      gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    }
    gl.bindVertexArray(this.boxVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.boxBuf);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.DYNAMIC_DRAW);
    gl.vertexAttrib4fv(2, b.color);
    gl.drawArrays(gl.LINES, 0, data.length / 3);
    gl.bindVertexArray(null);
  }

  drawLabels(M, f) {
    const ctx = this.overlay.getContext("2d");
    ctx.clearRect(0, 0, this.overlay.width, this.overlay.height);
    const b = this.scene.bbox;
    if (!this.scene.bbox || !this.tickEdges) return;
    const dpr = globalThis.devicePixelRatio || 1;
    ctx.font = `${Math.round(11 * dpr)}px sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    const c = b.color;
    ctx.fillStyle = `rgba(${255 * c[0]},${255 * c[1]},${255 * c[2]},${c[3]})`;
    for (const e of this.tickEdges) {
      const n = Math.hypot(...e.out) || 1;
      const off = [(e.out[0] / n) * 14 * dpr, (e.out[1] / n) * 14 * dpr];
      for (const t of b.ticks[e.axis]) {
        const p = e.p0.slice();
        p[e.axis] = t[0];
        const q = this.project(M, f, p);
        ctx.fillText(t[1], q[0] + off[0], q[1] + off[1]);
      }
      if (b.labels && b.labels[e.axis]) {
        const q = e.mid;
        ctx.fillText(b.labels[e.axis], q[0] + 2.6 * off[0], q[1] + 2.6 * off[1]);
      }
    }
  }

  // The picture as a PNG data URL: the WebGL canvas with the labels drawn over it.
  screenshot() {
    if (!this.gl) return null;
    const settled = this.opts.onSettled;
    this.opts.onSettled = null;
    this.drawNow();
    this.opts.onSettled = settled;
    const out = document.createElement("canvas");
    out.width = this.canvas.width;
    out.height = this.canvas.height;
    const ctx = out.getContext("2d");
    ctx.drawImage(this.canvas, 0, 0);
    ctx.drawImage(this.overlay, 0, 0);
    return out.toDataURL("image/png");
  }

  state() {
    return { R: this.R.slice(), zoom: this.zoom, pan: this.pan.slice(), frames: this.frames };
  }

  destroy() {
    if (this.resizeObs) this.resizeObs.disconnect();
    if (this.gl) this.clearItems();
    const all = globalThis.misc3dViewers || [];
    const i = all.indexOf(this);
    if (i >= 0) all.splice(i, 1);
  }
}

// Mounts a viewer for a scene spec (as the Python side writes it) into `el`.
export async function mount(el, spec, opts = {}) {
  const t_mount = performance.now();
  const v = new Viewer(el, { height: spec.height, fallbackPng: spec.fallback_png, ...opts });
  v.timings = { mount: t_mount, ctx: v.t_ctx, prog: v.t_prog, start: performance.now() };
  try {
    const scene = await decodeScene(spec);
    v.timings.decoded = performance.now();
    if (!scene.meshes.length && !scene.points.length) {
      v.error("misc3d: the scene is empty: nothing to draw.");
    }
    if (v.gl) v.setScene(scene);
    v.timings.uploaded = performance.now();
    for (const w of scene.warnings || []) v.error(w);
  } catch (err) {
    v.error("misc3d: " + (err && err.message ? err.message : String(err)));
  }
  return v;
}

// ---- anywidget ----------------------------------------------------------------------------

function render({ model, el }) {
  let viewer = null;
  let alive = true;
  let shown = null; // the spec drawn: its view, and how many meshes and point sets
  const sameView = (a, b) => JSON.stringify(a) === JSON.stringify(b);
  const start = async () => {
    const spec = model.get("scene");
    if (viewer && shown && sameView(spec.view, shown.view) &&
        (spec.meshes || []).length >= shown.nm && (spec.points || []).length >= shown.np) {
      // widget.add(): draw the new objects, keep the camera.
      const part = await decodeScene({ meshes: spec.meshes.slice(shown.nm),
        points: spec.points.slice(shown.np) });
      if (viewer.gl) viewer.addItems(part.meshes, part.points);
      for (const w of (spec.warnings || []).slice(shown.nw)) viewer.error(w);
    } else {
      if (viewer) { viewer.destroy(); el.innerHTML = ""; }
      viewer = await mount(el, { ...spec, height: model.get("height"),
        fallback_png: model.get("snapshot") || model.get("fallback_png") }, {
        // The picture shown, kept in the widget's state: what widget.screenshot() returns
        // while the kernel is busy, and what a saved notebook shows without WebGL.
        onSettled: (v) => {
          if (!alive) return;
          const url = v.screenshot();
          if (url) { model.set("snapshot", url.split(",")[1]); model.save_changes(); }
        },
      });
    }
    shown = { view: spec.view, nm: (spec.meshes || []).length, np: (spec.points || []).length,
      nw: (spec.warnings || []).length };
  };
  let ready = start();
  model.on("change:scene", () => { ready = ready.then(start); });
  model.on("change:height", () => {
    if (viewer) { viewer.box.style.height = model.get("height") + "px"; viewer.resize(); }
  });
  model.on("msg:custom", async (msg) => {
    await ready;
    if (!alive || !viewer) return;
    if (msg && msg.type === "screenshot") {
      const url = viewer.screenshot();
      model.send({ type: "screenshot", id: msg.id, png: url ? url.split(",")[1] : null,
        messages: viewer.messages, state: viewer.state() });
    } else if (msg && msg.type === "reset") {
      viewer.reset();
    }
  });
  return () => { alive = false; if (viewer) viewer.destroy(); };
}

export default { render };
