// Drives the Strahl wasm module (examples/web/wasm): copies the scene pack into its input
// buffer, renders 32x32 tiles and puts each on the canvas as it finishes.
//
// With ?test=1 in the URL the page renders with the parameters given there (precision,
// width, height, samples = samples per axis, repeat, simd) and POSTs the canvas pixels to
// /result with the module's name, which is how test.sh compares them with the host's render.

const TILE = 32;
const ERRORS = [
  "buffer too small", "bad dimensions", "tile out of bounds", "frame mismatch",
  "not finite", "zero vector", "not positive", "index out of range", "storage too small",
  "length mismatch", "too large", "map cycle", "singular transform", "field of view",
  "index of refraction", "bad pack", "unsupported",
];
const explain = (code) => ERRORS[-1 - code] ?? `error ${code}`;

// A function returning i32x4.splat(0): it validates only where the browser runs wasm SIMD.
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 8, 1, 6, 0, 65, 0, 253,
  17, 11,
]);
const params = new URLSearchParams(location.search);
// f32 takes the SIMD module where the browser has wasm SIMD (?simd=0 asks for the scalar one);
// both render the same bytes. Fixed point runs on scalars either way.
const simd = WebAssembly.validate(SIMD_PROBE) && params.get("simd") !== "0";
const moduleName = (precision) => (precision === "f32" && simd ? "f32-simd" : precision);

const modules = {};
async function kernel(precision) {
  const name = moduleName(precision);
  if (!modules[name]) {
    const bytes = await (await fetch(`build/strahl-${name}.wasm`)).arrayBuffer();
    const { instance } = await WebAssembly.instantiate(bytes, {});
    modules[name] = { exports: instance.exports, size: bytes.byteLength, name };
  }
  return modules[name];
}

let packBytes = null;
async function scenePack() {
  if (!packBytes) {
    packBytes = new Uint8Array(await (await fetch("build/showcase.strahl")).arrayBuffer());
  }
  return packBytes;
}

const nextFrame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));

async function render({ precision, width, height, samples }, canvas, status) {
  const { exports: k, size, name } = await kernel(precision);
  const pack = await scenePack();
  if (pack.length > k.strahl_input_capacity()) throw new Error("scene pack too large");
  new Uint8Array(k.memory.buffer, k.strahl_input(), pack.length).set(pack);
  const code = k.strahl_load(pack.length, precision === "fixed" ? 1 : 0, width, height, samples);
  if (code !== 0) throw new Error(`the kernel refused the scene: ${explain(code)}`);
  const w = k.strahl_width(), h = k.strahl_height();
  canvas.width = w;
  canvas.height = h;
  const ctx = canvas.getContext("2d");
  const start = performance.now();
  let kernelMs = 0;
  let tiles = 0;
  const total = Math.ceil(w / TILE) * Math.ceil(h / TILE);
  for (let y = 0; y < h; y += TILE) {
    for (let x = 0; x < w; x += TILE) {
      const tw = Math.min(TILE, w - x), th = Math.min(TILE, h - y);
      const t0 = performance.now();
      const rc = k.strahl_render_tile(x, y, tw, th);
      kernelMs += performance.now() - t0;
      if (rc !== 0) throw new Error(`tile ${x},${y}: ${explain(rc)}`);
      const px = new Uint8ClampedArray(k.memory.buffer, k.strahl_output(), tw * th * 4);
      ctx.putImageData(new ImageData(new Uint8ClampedArray(px), tw, th), x, y);
      tiles += 1;
      if (tiles % 8 === 0) {
        status.textContent = `${precision}: ${tiles}/${total} tiles`;
        await nextFrame();
      }
    }
  }
  const ms = performance.now() - start;
  status.textContent =
    `${precision} ${w}x${h}, ${samples * samples} spp: ${kernelMs.toFixed(1)} ms in the kernel, ` +
    `${ms.toFixed(1)} ms with drawing (module ${name}, ${size} bytes)`;
  return { ms, kernelMs, pixels: ctx.getImageData(0, 0, w, h).data, w, h, name };
}

const canvas = document.getElementById("canvas");
const status = document.getElementById("status");

if (params.get("test")) {
  const opts = {
    precision: params.get("precision") ?? "f32",
    width: Number(params.get("width") ?? 0),
    height: Number(params.get("height") ?? 0),
    samples: Number(params.get("samples") ?? 0),
  };
  // ?repeat=N renders N times and reports the median times (the pixels are the last
  // render's; every render gives the same).
  const repeat = Math.max(1, Number(params.get("repeat") ?? 1));
  let body, ms = -1, kernelMs = -1, error = "";
  try {
    const runs = [];
    for (let i = 0; i < repeat; i++) runs.push(await render(opts, canvas, status));
    const median = (key) => runs.map((r) => r[key]).sort((a, b) => a - b)[runs.length >> 1];
    body = runs[runs.length - 1].pixels;
    ms = median("ms");
    kernelMs = median("kernelMs");
  } catch (e) {
    error = String(e);
    body = new Uint8Array(0);
  }
  await fetch(`/result?module=${moduleName(opts.precision)}&ms=${ms}&kernel_ms=${kernelMs}` +
    `&error=${encodeURIComponent(error)}`,
    { method: "POST", body });
} else {
  const form = document.getElementById("controls");
  const go = async (event) => {
    event?.preventDefault();
    try {
      await render({
        precision: document.getElementById("precision").value,
        width: Number(document.getElementById("width").value),
        height: Number(document.getElementById("height").value),
        samples: Number(document.getElementById("spp").value),
      }, canvas, status);
    } catch (e) {
      status.textContent = String(e);
    }
  };
  form.addEventListener("submit", go);
  go();
}
